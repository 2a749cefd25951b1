#include "shared/analysis/energy.h"

#include <algorithm>
#include <cmath>

namespace runout::analysis {

EnergyBudget energyBudget(const std::vector<double>& ke_trans, const std::vector<double>& ke_rot,
                          const std::vector<double>& potential, const std::vector<double>& elastic,
                          const std::vector<double>& dissipated_damping,
                          const std::vector<double>& dissipated_friction,
                          const std::vector<double>& dissipated_rolling) {
  EnergyBudget b;
  const std::vector<const std::vector<double>*> all = {
      &ke_trans,          &ke_rot, &potential, &elastic, &dissipated_damping, &dissipated_friction,
      &dissipated_rolling};
  const std::size_t n = ke_trans.size();
  for (const auto* s : all) {
    if (s->size() != n) {
      b.message = "energy series differ in length";
      return b;
    }
    for (double e : *s) {
      if (!std::isfinite(e)) {
        b.message = "non-finite energy sample";
        return b;
      }
    }
  }
  b.n = static_cast<int>(n);
  if (n < 2) {
    b.message = "needs at least 2 samples";
    return b;
  }
  auto total = [&](std::size_t k) {
    double e = 0.0;
    for (const auto* s : all) e += (*s)[k];
    return e;
  };
  const double e0 = total(0);
  for (std::size_t k = 1; k < n; ++k) b.max_residual_J = std::max(b.max_residual_J, std::abs(total(k) - e0));
  const std::size_t last = n - 1;
  b.initial_J = e0;
  b.released_J = potential[0] - potential[last];
  const double damp = dissipated_damping[last] - dissipated_damping[0];
  const double fric = dissipated_friction[last] - dissipated_friction[0];
  const double roll = dissipated_rolling[last] - dissipated_rolling[0];
  b.dissipated_J = damp + fric + roll;
  if (b.dissipated_J > 0.0) {
    b.closure_rel = b.max_residual_J / b.dissipated_J;
    b.damping_fraction = damp / b.dissipated_J;
    b.friction_fraction = fric / b.dissipated_J;
    b.rolling_fraction = roll / b.dissipated_J;
  }
  b.ok = true;
  return b;
}

}  // namespace runout::analysis
