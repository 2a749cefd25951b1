#include "server/runoutd/quotas.h"

#include <cstdio>

namespace runout::runoutd {

Result<bool> QuotaPolicy::checkCoreHours(store::JobStore& store, const std::string& user) const {
  if (core_hours <= 0 || !applies(user)) return true;
  auto used_ms = store.usedWallMs(user);
  if (!used_ms) return used_ms.error();
  const double used_h = static_cast<double>(*used_ms) / 3.6e6 * cores_per_job;
  if (used_h < core_hours) return true;
  char text[256];
  std::snprintf(text, sizeof text,
                "quota exceeded: user %s has used %.3g core-hours, the limit is %.3g core-hours per user "
                "(--quota-core-hours)",
                user.c_str(), used_h, core_hours);
  return Error{ErrorCode::kQuotaExceeded, text, ""};
}

}  // namespace runout::runoutd
