// Vertical displacement correlation G(z) and its exponential fit (Man et al. 2021; PHYSICS.md 5,
// "Displacement correlation"). Works on plain data (positions and displacements), not on the engine.
#pragma once

#include <vector>

namespace runout::analysis {

/// G(z_k) on bins centred at z_k = k d, k = 1..K.
struct DisplacementCorrelation {
  std::vector<double> z_m;       ///< bin centres k d [m]
  std::vector<double> g;         ///< G(z_k) [-]; 0 where the bin has no pair
  std::vector<long long> pairs;  ///< unordered pairs i < j counted in the bin
  double mean_abs_dz_m = 0.0;    ///< < |dz_i| > over all grains [m]
};

/// G(z) = < dz_i dz_j [z - d/2 < |z_ij| <= z + d/2] [d_ij <= d/2] > / < |dz_i| >^2 over pairs i != j
/// (PHYSICS.md 5). d_ij = sqrt((x_i - x_j)^2 + (y_i - y_j)^2) is the pair's horizontal distance: our reading
/// of the paper's Heaviside factor is that only nearly vertically aligned pairs count. The numerator is the
/// mean over the pairs in the bin; the denominator the mean over all grains. dz_i = v_z,i dt [m].
/// z, x, y, dz: one entry per grain [m]; d: grain size [m] (> 0); K >= 1 bins. Bad input gives empty bins.
DisplacementCorrelation displacementCorrelation(const std::vector<double>& z, const std::vector<double>& x,
                                                const std::vector<double>& y, const std::vector<double>& dz,
                                                double d, int K);

/// G(z) = A exp(-z / xi).
struct ExponentialFit {
  double A = 0.0;    ///< amplitude [-]
  double xi = 0.0;   ///< correlation length [units of z]
  double rss = 0.0;  ///< residual sum of squares of G [-]
  bool ok = false;   ///< false: fewer than 2 usable points or no decay (xi <= 0 or not finite)
};

/// Least-squares fit of G = A exp(-z / xi): initial guess from a linear fit of log G on the points with G >
/// 0, then Levenberg-Marquardt (Eigen unsupported, analytic Jacobian) on G itself over all points.
ExponentialFit fitExponential(const std::vector<double>& z, const std::vector<double>& G);

}  // namespace runout::analysis
