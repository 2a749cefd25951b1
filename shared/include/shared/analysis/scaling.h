// Finite-size scaling collapse of the run-out and plain power laws (Man et al. 2021, eq. 3 and eq. 4;
// PHYSICS.md 5, "Finite-size scaling" and "Displacement correlation"). Works on plain data (one entry per
// run), not on the engine.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace runout::analysis {

/// Best collapse of R = L^(-beta1/nu) F[(alpha_eff - alpha_c_inf) L^(1/nu)], L = R_i/d (paper eq. 3).
/// Paper: nu = 1.39 +- 0.14, beta1 = 0.28 +- 0.04 with alpha_c_inf = 0.2.
struct ScalingCollapseFit {
  double nu = 0;         ///< correlation-length exponent [-]
  double beta1 = 0;      ///< run-out exponent [-]
  double nu_std = 0;     ///< bootstrap standard deviation of nu [-]; 0 when fewer than 2 resamples succeeded
  double beta1_std = 0;  ///< bootstrap standard deviation of beta1 [-]
  double alpha_c_inf = 0;  ///< the alpha_c_inf used (an input, not fitted) [-]
  double cost = 0;         ///< collapse cost at the optimum: mean squared residual of ln Y [-] (see below)
  double overlap = 0;   ///< share of points whose ln X lies inside another size's ln X range at the optimum
  int n = 0;            ///< points used
  int n_sizes = 0;      ///< distinct L among them
  int n_boot_ok = 0;    ///< bootstrap resamples whose fit succeeded
  bool ok = false;      ///< false: too few points or sizes, no overlap between sizes, or bad input
  std::string message;  ///< why it failed, or a note on the bootstrap; empty when all went well
};

/// Choices of the collapse cost.
struct ScalingCollapseSettings {
  int degree = 4;  ///< degree of the master-curve polynomial in ln X, 1..7
};

/// Finds (nu, beta1) that best collapse the runs onto one master curve.
///
/// Cost: in log-log coordinates u = ln X = ln(alpha_eff - alpha_c_inf) + a ln L and
/// v = ln Y = ln R + b ln L, with a = 1/nu and b = beta1/nu, one master curve v = P(u), a polynomial in u of
/// degree settings.degree (default 4), is fitted to all points by linear least squares for each (a, b); the
/// cost is the mean squared residual (1/n) sum_i (v_i - P(u_i))^2. This is the "spread around a smooth master
/// curve" of PHYSICS.md 5, with one global polynomial in place of the local master-curve fits of Houdayer &
/// Hartmann (2004, Phys. Rev. B 70, 014418) or the pairwise interpolation of Bhattacharjee & Seno (2001,
/// J. Phys. A 34, 6375): it is smooth in (a, b), so LM applies. The degree is set by the master curve's
/// shape: on exact data from a two-slope curve like the paper's (slope 1 below the transition, 0.5 above,
/// fig. 2(f) inset; X over three decades, L = 2.5 to 20) a cubic leaves a residual of 3e-3 in ln Y and biases
/// nu by +2 %, a quartic recovers nu and beta1 to 0.1 %, and degrees 5 to 7 gain nothing on noisy data
/// (measured with tests/shared/test_scaling.cpp's data). Working in logarithms makes the cost blind to common
/// rescalings of X and Y: multiplying X or Y by a constant shifts u or v, which P absorbs, so shrinking the
/// spread of X or Y (the trivial collapse of a cost measured in X, Y themselves, e.g. nu -> infinity) cannot
/// lower it. The residuals are relative errors of R, so every run weighs the same whatever its run-out. The
/// remaining degenerate direction, sizes pulled apart along u until each sits on its own stretch of P, leaves
/// each size's own curvature unexplained (a higher degree would let P follow it, one more reason to keep the
/// degree low); `overlap` reports how far the sizes share a range of X at the optimum, and a fit where no
/// point lies inside another size's range is reported as failed.
///
/// Search: a grid over a = 1/nu in [0.02, 2.5] (nu from 0.4 to 50) and b in [-2, 2], then Levenberg-Marquardt
/// (Eigen unsupported, forward-difference Jacobian) on the residual vector from the best grid node; the grid
/// optimum is kept when LM does not improve on it or leaves a > 0. Points with alpha_eff <= alpha_c_inf,
/// R <= 0 or L <= 0 (or non-finite) are dropped; needs >= degree + 4 points on >= 2 sizes (distinct L).
///
/// Uncertainty: n_boot resamples of the points with replacement, each refitted from scratch, drawn with a
/// std::mt19937_64 seeded with seed (index = floor(u * n), u = (x >> 11) * 2^-53, as bootstrapBreakPoint),
/// so the result is the same on every platform; nu_std and beta1_std are the sample standard deviations
/// over the resamples whose fit succeeded. n_boot = 0 skips the bootstrap.
ScalingCollapseFit fitScalingCollapse(const std::vector<double>& L, const std::vector<double>& alpha_eff,
                                      const std::vector<double>& R, double alpha_c_inf, int n_boot,
                                      std::uint64_t seed, const ScalingCollapseSettings& settings = {});

/// The collapsed coordinates for a plot (paper fig. 2(f)): X = (alpha_eff - alpha_c_inf) L^(1/nu),
/// Y = R L^(beta1/nu), one entry per input point, in input order (points the fit drops are not dropped
/// here; X is negative where alpha_eff < alpha_c_inf). X and Y are resized to the input size; different input
/// sizes or nu == 0 give empty X and Y.
void collapseCoordinates(const std::vector<double>& L, const std::vector<double>& alpha_eff,
                         const std::vector<double>& R, double alpha_c_inf, double nu, double beta1,
                         std::vector<double>* X, std::vector<double>* Y);

/// y = A x^p.
struct PowerLawFit {
  double A = 0;           ///< amplitude [units of y / units of x^p]
  double p = 0;           ///< exponent [-]
  double A_std = 0;       ///< standard error of A (delta method: A times the standard error of ln A)
  double p_std = 0;       ///< standard error of p [-]
  double rss = 0;         ///< residual sum of squares of ln y (weighted when weights were given) [-]
  int n = 0;              ///< points used (x > 0 and y > 0)
  bool weighted = false;  ///< the fit used per-point weights
  bool ok = false;        ///< false: fewer than 3 usable points or all x equal
};

/// Least squares of ln y = ln A + p ln x (points with x <= 0 or y <= 0 dropped); standard errors from the
/// residual variance rss / (n - 2). For the correlation length, xi/H_t ~ (alpha_eff - alpha_c_inf)^(-zeta)
/// (paper eq. 4, zeta = 0.89): zeta = -p. weights: empty (ordinary least squares) or one per point, finite
/// and > 0 (1 / se(ln y)^2 for means of replicates); weighted sums throughout, and the standard errors
/// still scale with the weighted residual variance (so weights that are right only up to a factor give
/// the right errors).
PowerLawFit fitPowerLaw(const std::vector<double>& x, const std::vector<double>& y,
                        const std::vector<double>& weights = {});

}  // namespace runout::analysis
