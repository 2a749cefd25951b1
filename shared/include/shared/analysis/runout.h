// Run-out by the paper's histogram rule (Man et al. 2021, section 2.2; PHYSICS.md 5) and the aspect
// ratios it is plotted against. Works on plain data (radial distances), not on the engine.
#pragma once

#include <vector>

namespace runout::analysis {

/// Settings of the histogram rule.
struct RunoutSettings {
  double bin_width_m = 0.0;  ///< dr [m]; the default used by the tools is one grain size d
  double threshold = 0.05;   ///< R_inf is the largest r with P_dm(r) >= threshold * max P_dm
};

/// P_dm(r) = N(r - dr/2, r + dr/2) / (r N_total) on bins centred at r_k = (k + 1/2) dr.
struct RunoutHistogram {
  double bin_width_m = 0.0;
  std::vector<double> r_m;   ///< bin centres [m]
  std::vector<int> count;    ///< grains per bin
  std::vector<double> p_dm;  ///< [1/m]
  double p_max = 0.0;        ///< max P_dm [1/m]
  double R_inf_m = 0.0;      ///< final radius [m]: the centre of the outermost bin at or above threshold
  int n_total = 0;
};

/// Histogram of the grains' distances from the column axis and the final radius it gives.
/// Empty input gives R_inf = 0. bin_width_m must be > 0.
RunoutHistogram runoutHistogram(const std::vector<double>& radial_m, const RunoutSettings& settings);

/// Normalised run-out R = (R_inf - R_i) / R_i.
inline double normalisedRunout(double R_inf_m, double R_i_m) { return (R_inf_m - R_i_m) / R_i_m; }

/// alpha_eff = alpha (mu_w + beta mu_p)^(-1/2) (paper eq. 1; beta = 2 in its figure 2).
double effectiveAspectRatio(double alpha, double mu_w, double mu_p, double beta = 2.0);

}  // namespace runout::analysis
