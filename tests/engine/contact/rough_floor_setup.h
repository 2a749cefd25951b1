// Set-up shared by the rough-floor tests (test_rough_floor.cpp for spheres, test_rough_floor_voronoi.cpp for
// sphero-polyhedra): one contact material for every pair and wall, and solver parameters with a rough floor.
#pragma once

#include <cmath>

#include "engine/contact/contact_law.h"
#include "engine/world/solver.h"

namespace runout::engine::rough_test {

/// k_t = k_n / 2, the damping ratio of restitution e, friction mu and rolling friction mu_roll.
inline ContactMaterial material(double k_n, double e, double mu, double mu_roll = 0.0) {
  ContactMaterial m;
  m.k_n = k_n;
  m.k_t = 0.5 * k_n;
  m.zeta = dampingRatioForRestitution(e);
  m.mu = mu;
  m.mu_roll = mu_roll;
  return m;
}

/// Default parameters with `floor_m` for every contact, a rough floor of sphere radius r_f out to
/// extent_m, and dt = dt_factor sqrt(m_grain / k_n).
inline SolverParams params(double k_n, double r_f, double m_grain, double extent_m,
                           const ContactMaterial& floor_m, double dt_factor) {
  SolverParams p;
  p.dt_s = dt_factor * std::sqrt(m_grain / k_n);
  p.grain_grain = floor_m;
  p.grain_floor = floor_m;
  p.grain_tube = floor_m;
  p.rough_floor = {r_f, extent_m};
  return p;
}

}  // namespace runout::engine::rough_test
