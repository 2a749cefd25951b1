#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "shared/analysis/correlation.h"

namespace runout::analysis {
namespace {

double gauss(std::mt19937_64& rng) {
  auto u = [&] { return static_cast<double>(rng() >> 11) * 0x1p-53; };
  const double u1 = 1.0 - u(), u2 = u();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

TEST(DisplacementCorrelation, BinsOnlyVerticallyAlignedPairs) {
  const double d = 0.01;
  // Grains 0,1 stacked (|z| = d); grain 2 beside grain 0 (d_ij = d > d/2); grain 3 at 2d above grain 0,
  // offset by 0.4 d horizontally (counted).
  const std::vector<double> z = {0.0, d, 0.0, 2.0 * d};
  const std::vector<double> x = {0.0, 0.0, d, 0.4 * d};
  const std::vector<double> y = {0.0, 0.0, 0.0, 0.0};
  const std::vector<double> dz = {1.0, 2.0, 4.0, -1.0};
  const DisplacementCorrelation c = displacementCorrelation(z, x, y, dz, d, 3);
  ASSERT_EQ(c.g.size(), 3u);
  EXPECT_DOUBLE_EQ(c.mean_abs_dz_m, 2.0);
  EXPECT_DOUBLE_EQ(c.z_m[0], d);
  EXPECT_EQ(c.pairs[0], 2);  // (0,1) and (1,3)
  EXPECT_EQ(c.pairs[1], 1);  // (0,3)
  EXPECT_EQ(c.pairs[2], 0);
  EXPECT_DOUBLE_EQ(c.g[0], (1.0 * 2.0 + 2.0 * -1.0) / 2.0 / 4.0);
  EXPECT_DOUBLE_EQ(c.g[1], -1.0 / 4.0);
  EXPECT_DOUBLE_EQ(c.g[2], 0.0);
}

TEST(DisplacementCorrelation, Ar1ColumnsGiveTheirCorrelationLength) {
  // Columns of grains spaced d with dz an AR(1) sequence of unit variance and lag-one correlation
  // exp(-d / xi0): <dz_i dz_j> = exp(-|z_ij| / xi0), <|dz|> = sqrt(2 / pi), so G = (pi / 2) exp(-z / xi0).
  const double d = 0.002, xi0 = 4.0 * d, rho = std::exp(-d / xi0);
  std::mt19937_64 rng(2021);
  std::vector<double> z, x, y, dz;
  for (int c = 0; c < 100; ++c) {
    double v = gauss(rng);
    for (int k = 0; k < 200; ++k) {
      z.push_back(k * d);
      x.push_back((c % 10) * 2.0 * d);
      y.push_back((c / 10) * 2.0 * d);
      dz.push_back(v);
      v = rho * v + std::sqrt(1.0 - rho * rho) * gauss(rng);
    }
  }
  const DisplacementCorrelation corr = displacementCorrelation(z, x, y, dz, d, 12);
  EXPECT_EQ(corr.pairs[0], 100 * 199);
  const ExponentialFit f = fitExponential(corr.z_m, corr.g);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.xi, xi0, 0.15 * xi0);
  EXPECT_NEAR(f.A, std::numbers::pi / 2.0, 0.2);
}

TEST(ExponentialFit, ExactDataIsExact) {
  std::vector<double> z, g;
  for (int k = 1; k <= 10; ++k) {
    z.push_back(k * 0.5);
    g.push_back(1.3 * std::exp(-k * 0.5 / 1.7));
  }
  const ExponentialFit f = fitExponential(z, g);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.A, 1.3, 1e-8);
  EXPECT_NEAR(f.xi, 1.7, 1e-8);
}

TEST(ExponentialFit, RejectsGrowthAndTooFewPoints) {
  EXPECT_FALSE(fitExponential({1.0, 2.0, 3.0}, {1.0, 2.0, 4.0}).ok);
  EXPECT_FALSE(fitExponential({1.0}, {1.0}).ok);
}

}  // namespace
}  // namespace runout::analysis
