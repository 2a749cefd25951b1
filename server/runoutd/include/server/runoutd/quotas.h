// Per-user quotas of runoutd (docs/server.md, "Quotas and fair share"): queued jobs and core-hours,
// checked at submit by the handlers; running jobs, enforced by the scheduler. Admins are exempt.
#pragma once

#include <cstdint>
#include <functional>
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
  std::set<std::string> admins;  ///< exempt from every quota (--admin USER)
  /// Also exempt: whom this says is an admin. runoutd asks its ZAP handler's current users table (the
  /// users file's "admin" role), so a reload takes effect at the next submit or claim. Copying that
  /// table's admins into `admins` at start and reload was rejected: the reload happens on the ZAP
  /// thread, and a copy would need a second path to reach the handler and the scheduler. Empty: only
  /// `admins` counts.
  std::function<bool(const std::string& user)> is_admin_role;

  /// Whether `user` is an admin (named by --admin or an admin in the users file).
  bool isAdmin(const std::string& user) const {
    return admins.count(user) != 0 || (is_admin_role && is_admin_role(user));
  }

  /// Whether quotas apply to `user`.
  bool applies(const std::string& user) const { return !isAdmin(user); }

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
