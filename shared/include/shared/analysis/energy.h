// Energy budget of a run and how well it closes (PHYSICS.md 5, "Energy"). Works on plain data (the energy
// time series a run records), not on the engine.
#pragma once

#include <string>
#include <vector>

namespace runout::analysis {

/// Closure of E_total(t) = ke_trans + ke_rot + potential + elastic + dissipated_damping +
/// dissipated_friction + dissipated_rolling, which is constant for an exact integrator (gravity is the only
/// external force; the removed tube does no work after t = 0). All energies [J].
struct EnergyBudget {
  double initial_J = 0;     ///< E_total at the first sample [J]
  double released_J = 0;    ///< potential at the first sample minus potential at the last [J]
  double dissipated_J = 0;  ///< damping + friction + rolling dissipated between the first and last sample [J]
  double max_residual_J = 0;     ///< max over samples of |E_total(t) - E_total(t0)| [J]
  double closure_rel = 0;        ///< max_residual_J / dissipated_J [-]; 0 when nothing was dissipated
  double damping_fraction = 0;   ///< share of dissipated_J by normal/tangential viscous damping [-]
  double friction_fraction = 0;  ///< share of dissipated_J by Coulomb sliding [-]
  double rolling_fraction = 0;   ///< share of dissipated_J by rolling resistance [-]
  int n = 0;                     ///< samples
  bool ok = false;               ///< false: fewer than 2 samples, different lengths or a non-finite value
  std::string message;           ///< why it failed; empty when ok
};

/// Budget of the recorded series, one entry per sample, all the same length (>= 2) [J]. The dissipated
/// energies are cumulative counters; the budget uses their growth since the first sample (the end values
/// themselves when the counters start at zero, as the engine's do), so a record that starts late still
/// closes. closure_rel measures the integrator's energy error against the energy the run actually lost,
/// the scale that matters for the dissipation shares (a residual relative to initial_J would look small just
/// because the potential energy is large). A run with nothing dissipated reports closure_rel = 0 and the
/// residual in max_residual_J only.
EnergyBudget energyBudget(const std::vector<double>& ke_trans, const std::vector<double>& ke_rot,
                          const std::vector<double>& potential, const std::vector<double>& elastic,
                          const std::vector<double>& dissipated_damping,
                          const std::vector<double>& dissipated_friction,
                          const std::vector<double>& dissipated_rolling);

}  // namespace runout::analysis
