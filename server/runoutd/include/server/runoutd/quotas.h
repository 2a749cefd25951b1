// Per-user quotas of runoutd (docs/server.md, "Quotas and fair share"): queued jobs and core-hours,
// checked at submit by the handlers; running jobs, enforced by the scheduler. Admins are exempt.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>

#include "server/store/job_store.h"
#include "shared/base/status.h"

namespace runout::runoutd {

/// The quotas of one server; 0 in a field means no limit.
struct QuotaPolicy {
  std::int64_t queued_jobs = 0;  ///< PENDING jobs per user
  int running_jobs = 0;          ///< RUNNING jobs per user
  double core_hours = 0;         ///< core-hours per user, all time [h]
  int cores_per_job = 1;         ///< cores one running job counts for
  std::set<std::string> admins;  ///< exempt from every quota

  /// Whether quotas apply to `user`.
  bool applies(const std::string& user) const { return admins.count(user) == 0; }

  /// The PENDING-jobs limit for `user` (nullopt: none), for JobSubmission::max_pending.
  std::optional<std::int64_t> maxPending(const std::string& user) const {
    if (queued_jobs <= 0 || !applies(user)) return std::nullopt;
    return queued_jobs;
  }

  /// Whether `user` may start another job with `running` of theirs RUNNING.
  bool mayRun(const std::string& user, int running) const {
    return running_jobs <= 0 || !applies(user) || running < running_jobs;
  }

  /// quota_exceeded when `user` has used its core-hours (counted from the store: wall time of its
  /// jobs' latest attempts, times cores_per_job); true otherwise.
  Result<bool> checkCoreHours(store::JobStore& store, const std::string& user) const;
};

}  // namespace runout::runoutd
