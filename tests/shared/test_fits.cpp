#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "gauss.h"
#include "shared/analysis/fits.h"

namespace runout::analysis {
namespace {

double planted(double a) {
  constexpr double kAc = 3.0, kRc = 2.5;
  return a <= kAc ? kRc * std::pow(a / kAc, 1.0) : kRc * std::pow(a / kAc, 0.5);
}

void plantedData(std::vector<double>& a, std::vector<double>& R, double noise, std::uint64_t seed) {
  Gauss g(seed);
  a.clear();
  R.clear();
  for (int i = 0; i < 20; ++i) {
    const double ai = 0.5 * std::pow(12.0 / 0.5, i / 19.0);
    a.push_back(ai);
    R.push_back(planted(ai) * (1.0 + noise * g()));
  }
}

TEST(BreakPoint, ExactDataGivesThePlantedBreak) {
  std::vector<double> a, R;
  plantedData(a, R, 0.0, 1);
  const BreakPointFit f = fitBreakPoint(a, R);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_EQ(f.n, 20);
  EXPECT_NEAR(f.alpha_c, 3.0, 1e-6);
  EXPECT_NEAR(f.R_c, 2.5, 1e-6);
  EXPECT_NEAR(f.slope_below, 1.0, 1e-6);
  EXPECT_NEAR(f.slope_above, 0.5, 1e-6);
  EXPECT_LT(f.rss, 1e-12);
}

TEST(BreakPoint, NoisyDataRecoversThePlantedBreak) {
  std::vector<double> a, R;
  plantedData(a, R, 0.02, 42);
  const BreakPointFit f = fitBreakPoint(a, R);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_NEAR(f.alpha_c, 3.0, 0.3);
  EXPECT_NEAR(f.R_c, 2.5, 0.125);
  EXPECT_NEAR(f.slope_below, 1.0, 0.15);
  EXPECT_NEAR(f.slope_above, 0.5, 0.1);
}

TEST(BreakPoint, BootstrapSpreadIsPositiveAndCoversTheTruth) {
  std::vector<double> a, R;
  plantedData(a, R, 0.02, 42);
  const BreakPointBootstrap b = bootstrapBreakPoint(a, R, 200, 7);
  ASSERT_TRUE(b.ok);
  EXPECT_GT(b.n_ok, 150);
  EXPECT_GT(b.alpha_c_std, 0.0);
  EXPECT_GT(b.R_c_std, 0.0);
  EXPECT_LT(std::abs(b.alpha_c_mean - 3.0), 3.0 * b.alpha_c_std);
  EXPECT_LT(std::abs(b.R_c_mean - 2.5), 3.0 * b.R_c_std);
  // Deterministic for a seed.
  const BreakPointBootstrap b2 = bootstrapBreakPoint(a, R, 200, 7);
  EXPECT_EQ(b.alpha_c_mean, b2.alpha_c_mean);
  EXPECT_EQ(b.R_c_std, b2.R_c_std);
}

TEST(BreakPoint, RejectsTooFewPositivePoints) {
  const BreakPointFit f = fitBreakPoint({1.0, 2.0, 3.0, 4.0, 5.0}, {1.0, 2.0, 0.0, -1.0, 3.0});
  EXPECT_FALSE(f.ok);
  EXPECT_EQ(f.n, 3);
  EXPECT_FALSE(f.message.empty());
  EXPECT_FALSE(fitBreakPoint({1.0, 2.0}, {1.0}).ok);
}

const std::vector<double> kSizes = {2, 2.5, 3.75, 5, 7.5, 10, 12.5, 15, 17.5, 20, 30};  // paper's R_i/d

// Cramer-Rao bound at 1 % noise: sd(c_inf) = 0.058, sd(a) = 0.18, sd(b) = 0.014.
TEST(PowerLawOffset, RecoversTheAlphaCSizeLaw) {
  Gauss g(3);
  std::vector<double> y;
  for (double x : kSizes) y.push_back((0.2 + 16.0 * std::pow(x, -0.75)) * (1.0 + 0.01 * g()));
  const PowerLawOffsetFit f = fitPowerLawOffset(kSizes, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.a, 16.0, 1.6);
  EXPECT_NEAR(f.b, -0.75, 0.05);
  EXPECT_NEAR(f.c_inf, 0.2, 0.1);
}

// The R_c law is nearly degenerate over R_i/d in [2, 30]: with 1 % noise the Cramer-Rao bound is
// sd(c_inf) = 0.39, sd(a) = 0.31, sd(b) = 0.040, so c_inf within 0.1 needs about 0.1 % noise
// (sd(c_inf) = 0.039). At 1 % the test allows 3 sd of the bound.
TEST(PowerLawOffset, RecoversTheRcSizeLawAtOnePercentWithinTheCramerRaoBound) {
  Gauss g(4);
  std::vector<double> y;
  for (double x : kSizes) y.push_back((0.732 + 5.4 * std::pow(x, -0.3)) * (1.0 + 0.01 * g()));
  const PowerLawOffsetFit f = fitPowerLawOffset(kSizes, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.a, 5.4, 3.0 * 0.31);
  EXPECT_NEAR(f.b, -0.3, 3.0 * 0.040);
  EXPECT_NEAR(f.c_inf, 0.732, 3.0 * 0.39);
}

TEST(PowerLawOffset, RecoversTheRcSizeLawAtPointOnePercent) {
  Gauss g(4);
  std::vector<double> y;
  for (double x : kSizes) y.push_back((0.732 + 5.4 * std::pow(x, -0.3)) * (1.0 + 0.001 * g()));
  const PowerLawOffsetFit f = fitPowerLawOffset(kSizes, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.a, 5.4, 0.54);
  EXPECT_NEAR(f.b, -0.3, 0.05);
  EXPECT_NEAR(f.c_inf, 0.732, 0.1);
}

TEST(PowerLawOffset, ExactDataIsExact) {
  std::vector<double> y;
  for (double x : kSizes) y.push_back(0.732 + 5.4 * std::pow(x, -0.3));
  const PowerLawOffsetFit f = fitPowerLawOffset(kSizes, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.a, 5.4, 1e-4);
  EXPECT_NEAR(f.b, -0.3, 1e-5);
  EXPECT_NEAR(f.c_inf, 0.732, 1e-4);
}

TEST(PowerLawOffset, RejectsBadInput) {
  EXPECT_FALSE(fitPowerLawOffset({1, 2, 3}, {1, 2, 3}).ok);
  EXPECT_FALSE(fitPowerLawOffset({0, 1, 2, 3}, {1, 2, 3, 4}).ok);
}

}  // namespace
}  // namespace runout::analysis
