#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "gauss.h"
#include "shared/analysis/scaling.h"

namespace runout::analysis {
namespace {

constexpr double kNu = 1.39, kBeta1 = 0.28, kAcInf = 0.2;

// Master curve with the paper's two slopes in log-log (fig. 2(f) inset): F ~ 0.7 X below X0 = 15, ~ X^0.5
// above.
double master(double X) { return 0.7 * X / (1.0 + std::sqrt(X / 15.0)); }

struct Runs {
  std::vector<double> L, a, R;
};

// Sizes L, each with the same n_alpha effective aspect ratios from 0.3 to 30 (log-spaced, as a study would
// choose them), R from the planted law with multiplicative Gaussian noise.
Runs planted(const std::vector<double>& sizes, int n_alpha, double noise, std::uint64_t seed) {
  Gauss g(seed);
  Runs r;
  for (double L : sizes)
    for (int k = 0; k < n_alpha; ++k) {
      const double a = 0.3 * std::pow(100.0, k / (n_alpha - 1.0));
      const double X = (a - kAcInf) * std::pow(L, 1.0 / kNu);
      r.L.push_back(L);
      r.a.push_back(a);
      r.R.push_back(std::pow(L, -kBeta1 / kNu) * master(X) * (1.0 + noise * g()));
    }
  return r;
}

TEST(ScalingCollapse, ExactDataGiveThePlantedExponents) {
  const Runs r = planted({2.5, 5.0, 10.0, 20.0}, 10, 0.0, 1);
  const ScalingCollapseFit f = fitScalingCollapse(r.L, r.a, r.R, kAcInf, 0, 0);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_EQ(f.n, 40);
  EXPECT_EQ(f.n_sizes, 4);
  EXPECT_DOUBLE_EQ(f.alpha_c_inf, kAcInf);
  // Degree 4 holds this master curve to a residual of about 4e-4 in ln Y: nu 1.3891, beta1 0.2802. (Degree 3
  // leaves 3e-3 and biases nu to 1.422, beta1 to 0.268; see the cost's doc comment.)
  EXPECT_NEAR(f.nu, kNu, 0.003 * kNu);
  EXPECT_NEAR(f.beta1, kBeta1, 0.002);
  EXPECT_LT(f.cost, 1e-6);
  EXPECT_GT(f.overlap, 0.9);
  ScalingCollapseSettings cubic;
  cubic.degree = 3;
  const ScalingCollapseFit c = fitScalingCollapse(r.L, r.a, r.R, kAcInf, 0, 0, cubic);
  ASSERT_TRUE(c.ok) << c.message;
  EXPECT_GT(c.cost, 10.0 * f.cost);
  EXPECT_GT(std::abs(c.nu - kNu), 0.01 * kNu);
}

TEST(ScalingCollapse, NoisyDataRecoverThePlantedExponentsWithinTheBootstrapError) {
  const Runs r = planted({2.5, 5.0, 10.0, 20.0}, 10, 0.015, 7);
  // 1.5 % noise on 40 runs: nu comes out at 1.380 +- 0.094 (bootstrap, 100 resamples), beta1 at
  // 0.286 +- 0.038, the same size of error as the paper's (+- 0.14, +- 0.04). The tolerance is the larger of
  // the two checks below: within 10 % (a planted value the fit could miss by more has a useless error bar)
  // and within 3 bootstrap sigmas.
  const ScalingCollapseFit f = fitScalingCollapse(r.L, r.a, r.R, kAcInf, 100, 11);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_GT(f.n_boot_ok, 95);
  EXPECT_NEAR(f.nu, kNu, 0.1 * kNu);
  EXPECT_NEAR(f.beta1, kBeta1, 0.1 * kBeta1);
  EXPECT_NEAR(f.nu, kNu, 3.0 * f.nu_std);
  EXPECT_NEAR(f.beta1, kBeta1, 3.0 * f.beta1_std);
  EXPECT_GT(f.nu_std, 0.0);
  EXPECT_LT(f.nu_std, 0.1 * kNu);
  // Same seed, same answer.
  const ScalingCollapseFit g = fitScalingCollapse(r.L, r.a, r.R, kAcInf, 100, 11);
  EXPECT_EQ(g.nu_std, f.nu_std);
  EXPECT_EQ(g.beta1, f.beta1);
}

TEST(ScalingCollapse, TwoSmallSizesGiveAFiniteAnswerWithAWideError) {
  // 2 sizes x 4 runs: just the 8 points a quartic master curve needs. The fit still answers (nu 2.2 +- 0.8,
  // beta1 -0.08 +- 0.56 here), with an error bar that says how little it knows; resamples with too few
  // distinct points are skipped, not fitted.
  const Runs r = planted({5.0, 10.0}, 4, 0.015, 3);
  const ScalingCollapseFit f = fitScalingCollapse(r.L, r.a, r.R, kAcInf, 50, 5);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_EQ(f.n, 8);
  EXPECT_EQ(f.n_sizes, 2);
  EXPECT_TRUE(std::isfinite(f.nu) && f.nu > 0.0);
  EXPECT_TRUE(std::isfinite(f.beta1));
  EXPECT_GT(f.n_boot_ok, 10);
  EXPECT_LT(f.n_boot_ok, 50);
  EXPECT_GT(f.nu_std, 0.2);  // far wider than with 40 runs on 4 sizes
  EXPECT_NEAR(f.nu, kNu, 3.0 * f.nu_std);
  EXPECT_NEAR(f.beta1, kBeta1, 3.0 * f.beta1_std);
}

TEST(ScalingCollapse, OneSizeTooFewPointsAndBadInputFail) {
  const Runs one = planted({5.0}, 10, 0.0, 1);
  const ScalingCollapseFit f1 = fitScalingCollapse(one.L, one.a, one.R, kAcInf, 0, 0);
  EXPECT_FALSE(f1.ok);
  EXPECT_EQ(f1.n_sizes, 1);
  EXPECT_FALSE(f1.message.empty());
  const Runs few = planted({5.0, 10.0}, 3, 0.0, 1);
  EXPECT_FALSE(fitScalingCollapse(few.L, few.a, few.R, kAcInf, 0, 0).ok);
  // Points at or below alpha_c_inf and R <= 0 are dropped.
  Runs r = planted({5.0, 10.0}, 5, 0.0, 1);
  r.L.push_back(5.0);
  r.a.push_back(0.2);
  r.R.push_back(1.0);
  r.L.push_back(5.0);
  r.a.push_back(2.0);
  r.R.push_back(0.0);
  EXPECT_EQ(fitScalingCollapse(r.L, r.a, r.R, kAcInf, 0, 0).n, 10);
  EXPECT_FALSE(fitScalingCollapse({1.0}, {1.0, 2.0}, {1.0}, kAcInf, 0, 0).ok);
}

TEST(ScalingCollapse, CoordinatesCollapseThePlantedData) {
  const Runs r = planted({2.5, 20.0}, 5, 0.0, 1);
  std::vector<double> X, Y;
  collapseCoordinates(r.L, r.a, r.R, kAcInf, kNu, kBeta1, &X, &Y);
  ASSERT_EQ(X.size(), r.L.size());
  ASSERT_EQ(Y.size(), r.L.size());
  for (std::size_t i = 0; i < X.size(); ++i) {
    EXPECT_NEAR(X[i], (r.a[i] - kAcInf) * std::pow(r.L[i], 1.0 / kNu), 1e-12 * X[i]);
    EXPECT_NEAR(Y[i], master(X[i]), 1e-12 * Y[i]);
  }
  collapseCoordinates({1.0}, {1.0, 2.0}, {1.0}, kAcInf, kNu, kBeta1, &X, &Y);
  EXPECT_TRUE(X.empty());
  EXPECT_TRUE(Y.empty());
}

TEST(PowerLaw, ExactDataAreExact) {
  std::vector<double> x, y;
  for (int k = 0; k < 8; ++k) {
    x.push_back(0.1 * std::pow(2.0, k));
    y.push_back(0.35 * std::pow(x.back(), -0.89));
  }
  x.push_back(-1.0);  // dropped
  y.push_back(1.0);
  x.push_back(1.0);
  y.push_back(0.0);  // dropped
  const PowerLawFit f = fitPowerLaw(x, y);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.n, 8);
  EXPECT_NEAR(f.A, 0.35, 1e-12);
  EXPECT_NEAR(f.p, -0.89, 1e-12);
  EXPECT_LT(f.rss, 1e-24);
  EXPECT_LT(f.p_std, 1e-10);
}

TEST(PowerLaw, NoisyDataWithinTheirStandardErrors) {
  // 5 % multiplicative noise over two decades: p within 3 standard errors, and the standard error itself
  // close to sigma / sqrt(Sxx) of the design (0.05 / sqrt(Sxx)).
  Gauss g(99);
  std::vector<double> x, y;
  double mu = 0.0;
  for (int k = 0; k < 30; ++k) {
    x.push_back(0.05 * std::pow(100.0, k / 29.0));
    y.push_back(0.35 * std::pow(x.back(), -0.89) * std::exp(0.05 * g()));
    mu += std::log(x.back()) / 30.0;
  }
  double sxx = 0.0;
  for (double xi : x) sxx += (std::log(xi) - mu) * (std::log(xi) - mu);
  const PowerLawFit f = fitPowerLaw(x, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.p, -0.89, 3.0 * f.p_std);
  EXPECT_NEAR(f.A, 0.35, 3.0 * f.A_std);
  EXPECT_NEAR(f.p_std, 0.05 / std::sqrt(sxx), 0.35 * 0.05 / std::sqrt(sxx));
  EXPECT_FALSE(fitPowerLaw({1.0, 2.0}, {1.0, 2.0}).ok);
  EXPECT_FALSE(fitPowerLaw({2.0, 2.0, 2.0}, {1.0, 2.0, 3.0}).ok);
}

}  // namespace
}  // namespace runout::analysis
