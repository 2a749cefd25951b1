// The paper's across-runs fits (PHYSICS.md 5) on a study of points, each the replicates of one
// configuration: the transition point per size, the size laws, the finite-size-scaling collapse and the
// correlation-length law, fitted to the point means, and a bootstrap over the replicates that carries their
// spread into every fitted number. Works on plain data; the client gathers it (client/analyze.h).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "shared/analysis/fits.h"
#include "shared/analysis/replicates.h"
#include "shared/analysis/scaling.h"

namespace runout::analysis {

/// One point of a study: the replicates of one configuration, one entry per run in each vector.
struct StudyPoint {
  double L = 0.0;                   ///< R_i / d of the configuration [-]
  std::vector<double> alpha_eff;    ///< per replicate (equal unless the build sets the height) [-]
  std::vector<double> R;            ///< run-out per replicate [-]
  std::vector<double> xi_over_H_t;  ///< per replicate; NaN where the run has no correlation [-]
};

/// A point's means as the fits see them.
struct PointMean {
  double L = 0.0;
  ReplicateStats alpha_eff;  ///< over the replicates
  ReplicateStats R;          ///< over the replicates: the fitted R is R.mean, its error bar R.se
  ReplicateStats xi;         ///< over the replicates that have xi (xi.n may be smaller than R.n)
};

/// How the break-point and xi fits weigh the point means (the size laws and the collapse are unweighted).
enum class Weighting {
  kNone,  ///< ordinary least squares: every point alike
  /// 1 / se_i^2 with each point's own standard error of ln y (se(y) / y): the textbook choice, but with 2-4
  /// replicates se_i is itself uncertain by 40-70 %, and a point whose replicates agree by chance dominates
  /// the fit (measured in tests/shared/test_study.cpp, 4 replicates, 40 noise draws: alpha_c scatters 1.3
  /// times more than unweighted, and the bootstrap sigma, which holds the weights fixed, is 0.61 of that
  /// scatter against 0.98 unweighted; planted break points came out 4-5 sigmas off)
  kStandardError,
  /// n_i / s^2 with one relative variance s^2 pooled over the fit's points (per size for the break point,
  /// over the study for xi), (sum (n_i - 1) s_i^2) / (sum (n_i - 1)): the per-point standard error
  /// s / sqrt(n_i) under the model that the relative seed scatter is the same along one curve. It weighs a
  /// point by its replicate count and not by its luck; with equal counts it equals kNone.
  kPooled,
};

/// "none", "se", "pooled".
const char* weightingName(Weighting w);

/// Choices of the study fits.
struct StudySettings {
  /// alpha_c_inf of the collapse and the xi law; NaN: the alpha_c size law's c_inf when it was fitted
  /// (>= 4 sizes) and is > 0, else the paper's 0.2.
  double alpha_c_inf = std::numeric_limits<double>::quiet_NaN();
  /// Weights of the break-point and xi fits. A fit whose points cannot all be weighted (kStandardError: a
  /// point with one replicate or zero spread; kPooled: no replicates to pool) is unweighted and says why.
  Weighting weighting = Weighting::kPooled;
  int n_boot_points = 200;       ///< resamples of the points (the per-fit bootstraps of fits.h, scaling.h)
  int n_boot_replicates = 1000;  ///< resamples of the replicates within each point (bootstrapStudy)
  std::uint64_t seed = 1;        ///< seed of both bootstraps
  ScalingCollapseSettings collapse;  ///< master-curve degree
};

/// One column size's transition point.
struct StudySize {
  double L = 0.0;
  std::vector<int> points;   ///< indices into the study's points, ascending mean alpha_eff
  BreakPointFit fit;         ///< on the point means
  BreakPointBootstrap boot;  ///< point-resampling bootstrap (n_boot_points)
  std::string weights;       ///< "1/se^2", "n/s_pooled^2" or "none (why)"
};

/// Every fit of a study, on the point means.
struct StudyFit {
  std::vector<PointMean> means;    ///< one per input point, in input order
  std::vector<StudySize> sizes;    ///< ascending L (sizes equal to 1e-6 relative are one)
  PowerLawOffsetFit alpha_c_law;   ///< alpha_c = c_inf + a L^b over the sizes whose break was found, >= 4
  PowerLawOffsetFit R_c_law;       ///< R_c likewise (unweighted: see bootstrapStudy for its errors)
  double alpha_c_inf = 0.0;        ///< used for the collapse and the xi law
  std::string alpha_c_inf_source;  ///< "setting", "size law", "paper"
  ScalingCollapseFit collapse;     ///< on the point means, unweighted (the cost weighs every point alike)
  PowerLawFit xi_law;        ///< xi / H_t = A (alpha_eff - alpha_c_inf)^p over points with xi; zeta = -p
  int xi_points = 0;         ///< points that entered the xi law
  std::string xi_weights;    ///< as StudySize::weights
  std::vector<double> w_R;   ///< weight of each point in the break-point fit (0: unweighted fit)
  std::vector<double> w_xi;  ///< weight of each point in the xi law (0: unweighted fit)
};

/// Fits the study: groups the points by L, fits each size's break point (with its point bootstrap), the
/// size laws when >= 4 sizes have a break, chooses alpha_c_inf, fits the collapse (with its point
/// bootstrap) when >= 2 sizes, and the xi law when >= 3 points carry xi above alpha_c_inf.
StudyFit fitStudy(const std::vector<StudyPoint>& points, const StudySettings& settings);

/// The distribution of one fitted number over the replicate resamples.
struct Spread {
  double mean = std::numeric_limits<double>::quiet_NaN();  ///< over the resamples whose fit succeeded
  double sd = std::numeric_limits<double>::quiet_NaN();    ///< sample standard deviation: the error bar
  int n_ok = 0;                                            ///< resamples whose fit succeeded
};

/// Replicate-bootstrap spreads of one size's break point.
struct SizeSpread {
  Spread alpha_c, R_c, slope_below, slope_above;
};

/// The bootstrap over replicates.
struct StudyBootstrap {
  bool ok = false;                ///< false: no point has two replicates (nothing to resample), or B = 0
  std::string message;            ///< why not ok; empty when ok
  int n_boot = 0;                 ///< resamples drawn
  int replicated_points = 0;      ///< points with >= 2 replicates (the others stay fixed in every resample)
  std::vector<SizeSpread> sizes;  ///< aligned with StudyFit::sizes
  Spread alpha_c_law_c_inf, alpha_c_law_a, alpha_c_law_b;
  Spread R_c_law_c_inf, R_c_law_a, R_c_law_b;
  Spread nu, beta1, zeta;
};

/// Bootstrap over replicates: n_boot_replicates times, each point's replicates are drawn with replacement
/// (n of n, the (alpha_eff, R, xi) of a run kept together), the point means recomputed and every fit of
/// fitStudy redone (without its point bootstraps), with the weights of `fit` held fixed (a resample of 2 or 3
/// replicates often repeats one run, and a zero spread would make its point's weight infinite). A fit that
/// fails in a resample is left out of that number's spread (n_ok says how many entered). When the original
/// alpha_c_inf came from the size law, each resample uses its own size law's c_inf, and the collapse and
/// xi fits of a resample whose size law fails are left out. Draws from a std::mt19937_64 seeded with
/// settings.seed (index = floor(u n), u = (x >> 11) 2^-53), so the output is the same on every platform.
StudyBootstrap bootstrapStudy(const std::vector<StudyPoint>& points, const StudyFit& fit,
                              const StudySettings& settings);

}  // namespace runout::analysis
