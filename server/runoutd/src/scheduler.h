// Which PENDING job runs next (docs/server.md "Scheduling"): round-robin over the users that have
// PENDING jobs, each user's own jobs in submission order, skipping users at their running-jobs quota.
// Its own class, apart from where jobs run (backend.h) and from the attempt's life (attempts.cpp): the
// same fairness holds for every backend. Internal to runoutd.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/runoutd/quotas.h"
#include "server/store/job_store.h"

namespace runout::runoutd {

/// The fair claim of the next job. Holds the round-robin position (one user name).
class Scheduler {
 public:
  /// `store` and `quotas` outlive the scheduler.
  Scheduler(store::JobStore& store, const QuotaPolicy& quotas) : store_(store), quotas_(quotas) {}
  /// Claims (PENDING -> RUNNING, worker = `worker_label`) the next job in fair order, given how many
  /// attempts each user runs now; nullopt when nothing may start (none pending, every waiting user at
  /// its quota, or the store failed: logged).
  std::optional<store::JobRecord> claim(const std::unordered_map<std::string, int>& running_by_user,
                                        std::string_view worker_label);

 private:
  store::JobStore& store_;
  const QuotaPolicy& quotas_;
  std::string last_claimed_user_;  ///< round-robin position
};

/// The RLIMIT_AS of a worker for a job [bytes]: 4 GiB (thread stacks, malloc arenas, libraries are
/// address space, not memory) plus 32 KiB per grain the config is estimated at, at most `cap` (0: none).
std::uint64_t workerMemoryLimit(double estimated_grains, std::uint64_t cap);

}  // namespace runout::runoutd
