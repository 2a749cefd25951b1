// The fair scheduler (scheduler.h).
//
// Why round-robin and not fair share by past usage: it needs no decay constant or usage history, it
// survives a restart unchanged (the position is one user name), and it gives the bound the service
// promises: with k users waiting, a user's next job is at most k - 1 claims away, so a new user's job
// starts within one slot turnover however many jobs another user queued. Fair share by usage would
// let a light user starve a heavy one that had a busy week; core-hour quotas bound usage instead.
// Each step is O(log n) on the store's jobs_pending_user index, so 2,000 queued jobs cost nothing.
#include "scheduler.h"

#include <algorithm>
#include <iostream>
#include <set>
#include <unordered_map>

namespace runout::runoutd {

std::uint64_t workerMemoryLimit(double estimated_grains, std::uint64_t cap) {
  if (cap == 0) return 0;
  std::uint64_t limit = std::uint64_t{4} << 30;
  limit += static_cast<std::uint64_t>(std::min(std::max(estimated_grains, 0.0), 1e9) * 32768.0);
  return std::min(limit, cap);
}

std::optional<store::JobRecord> Scheduler::claim(const std::unordered_map<std::string, int>& running,
                                                 std::string_view worker_label) {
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
    const auto r = running.find(user);
    if (!quotas_.mayRun(user, r == running.end() ? 0 : r->second)) continue;
    auto claimed = store_.claimNextOf(user, worker_label);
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
