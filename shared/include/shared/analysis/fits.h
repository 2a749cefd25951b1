// Fits of the paper's transition point and size laws (Man et al. 2021; PHYSICS.md 5).
// Work on plain data (aspect ratios, run-outs, sizes), not on the engine.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace runout::analysis {

/// Continuous two-segment fit of R(alpha_eff) in log-log space (PHYSICS.md 5, "Transition point"):
/// log R = log R_c + s1 (log alpha_eff - log alpha_c) for alpha_eff <= alpha_c, slope s2 above.
struct BreakPointFit {
  double alpha_c = 0.0;      ///< break aspect ratio [-]
  double R_c = 0.0;          ///< normalised run-out at the break [-]
  double slope_below = 0.0;  ///< s1, log-log slope below the break (paper: about 1) [-]
  double slope_above = 0.0;  ///< s2, log-log slope above the break (paper: about 0.5) [-]
  double rss = 0.0;          ///< residual sum of squares of log R (weighted when weights were given) [-]
  int n = 0;                 ///< points used (alpha_eff > 0 and R > 0)
  bool weighted = false;     ///< the fit used per-point weights
  bool ok = false;           ///< false: too few points or a degenerate data set; see message
  std::string message;       ///< why the fit failed; empty when ok
};

/// Least-squares break-point fit. For each candidate break the model is linear in (log R_c, s1, s2) and is
/// solved exactly (profile least squares); the break is searched on a grid over the data's log alpha_eff
/// range (at least two distinct alpha_eff on each side) and refined by golden-section search. Points with
/// alpha_eff <= 0 or R <= 0 are dropped; needs >= 4 remaining. Sizes must agree.
/// weights: empty (ordinary least squares), or one per point, finite and > 0, multiplying each squared
/// residual of log R: 1 / se(log R)^2 for points that are means of replicates (the replicates' standard error
/// of ln R, se(R) / R by the delta method), so a well-measured point pulls harder.
BreakPointFit fitBreakPoint(const std::vector<double>& alpha_eff, const std::vector<double>& R,
                            const std::vector<double>& weights = {});

/// Bootstrap of the break point: resampling of (alpha_eff, R) pairs with replacement.
struct BreakPointBootstrap {
  double alpha_c_mean = 0.0;  ///< mean of alpha_c over the successful resamples [-]
  double alpha_c_std = 0.0;   ///< sample standard deviation of alpha_c [-]
  double R_c_mean = 0.0;      ///< mean of R_c [-]
  double R_c_std = 0.0;       ///< sample standard deviation of R_c [-]
  int n_ok = 0;               ///< resamples whose fit succeeded (the others are skipped)
  bool ok = false;            ///< true when n_ok >= 2
};

/// n_boot resamples drawn with a std::mt19937_64 seeded with seed (index = floor(u * n),
/// u = (x >> 11) * 2^-53), so the result is the same on every platform. weights (empty or one per point) go
/// with their points into each resample's fitBreakPoint.
BreakPointBootstrap bootstrapBreakPoint(const std::vector<double>& alpha_eff, const std::vector<double>& R,
                                        int n_boot, std::uint64_t seed,
                                        const std::vector<double>& weights = {});

/// y = c_inf + a x^b (PHYSICS.md 5, "Size laws": alpha_c = alpha_c_inf + a1 (R_i/d)^b1, same for R_c).
struct PowerLawOffsetFit {
  double c_inf = 0.0;  ///< limit of y as x^b -> 0 [units of y]
  double a = 0.0;      ///< amplitude [units of y]
  double b = 0.0;      ///< exponent [-]
  double rss = 0.0;    ///< residual sum of squares of y [units of y squared]
  bool ok = false;     ///< false: fewer than 4 points, x <= 0, or no convergence
};

/// Least-squares fit of y = c_inf + a x^b. Initial guess: grid over b in [-3, 3] with (c_inf, a) solved
/// linearly for each b; then Levenberg-Marquardt (Eigen unsupported, analytic Jacobian) on all three.
/// Needs >= 4 points, all x > 0.
PowerLawOffsetFit fitPowerLawOffset(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace runout::analysis
