// Which PENDING job runs next (server_impl.h): round-robin over the users that have PENDING jobs, each
// user's own jobs in submission order, skipping users at their running-jobs quota.
//
// Why round-robin and not fair share by past usage: it needs no decay constant or usage history, it
// survives a restart unchanged (the position is one user name), and it gives the bound the service
// promises: with k users waiting, a user's next job is at most k - 1 claims away, so a new user's job
// starts within one slot turnover however many jobs another user queued. Fair share by usage would
// let a light user starve a heavy one that had a busy week; core-hour quotas bound usage instead.
// Each step is O(log n) on the store's jobs_pending_user index, so 2,000 queued jobs cost nothing.
#include <algorithm>
#include <iostream>
#include <set>
#include <unordered_map>

#include "proto/column_config.h"
#include "server_impl.h"

namespace runout::runoutd {

std::uint64_t workerMemoryLimit(const std::string& config_json, std::uint64_t cap) {
  if (cap == 0) return 0;
  std::uint64_t limit = std::uint64_t{4} << 30;
  if (auto config = proto::decodeColumnConfig(config_json)) {
    const double grains = proto::estimatedGrains(*config);
    limit += static_cast<std::uint64_t>(std::min(grains, 1e9) * 32768.0);
  }
  return std::min(limit, cap);
}

std::optional<store::JobRecord> ServerImpl::claimFair() {
  const QuotaPolicy& quotas = handler_->config().quotas;
  std::unordered_map<std::string, int> running;
  for (const auto& [pid, w] : workers_by_pid_) running[w.user] += w.finalized ? 0 : 1;
  std::set<std::string> visited;
  std::string after = last_claimed_user_;
  bool wrapped = false;
  for (;;) {
    auto next = store_.nextPendingUser(after);
    if (!next) {
      std::cerr << "runoutd: claim failed: " << next.error().describe() << std::endl;
      return std::nullopt;
    }
    if (!*next) {
      if (wrapped) return std::nullopt;  // nothing pending
      wrapped = true;
      after.clear();
      continue;
    }
    const std::string user = **next;
    after = user;
    if (!visited.insert(user).second) return std::nullopt;  // every waiting user is at its quota
    if (!quotas.mayRun(user, running[user])) continue;
    auto claimed = store_.claimNextOf(user, "local@" + host_);
    if (!claimed) {
      std::cerr << "runoutd: claim failed: " << claimed.error().describe() << std::endl;
      return std::nullopt;
    }
    if (!*claimed) continue;
    last_claimed_user_ = user;
    return **claimed;
  }
}

}  // namespace runout::runoutd
