#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "shared/analysis/profile.h"

namespace runout::analysis {
namespace {

TEST(DepositProfile, BinsByHorizontalDistanceAndTakesTheHighestTop) {
  // Bin width 1 mm. Grains at r = 0.5 mm (two, tops 3 and 5 mm), r = 2.5 mm (top 1.5 mm), r = 2.9 mm placed
  // on the diagonal (r = 2.9 mm, same bin, lower top), bin 1 empty.
  const double s = 2.9e-3 / std::sqrt(2.0);
  const std::vector<double> x = {0.5e-3, 0.0, 2.5e-3, s};
  const std::vector<double> y = {0.0, -0.5e-3, 0.0, s};
  const std::vector<double> z = {2.0e-3, 4.0e-3, 0.5e-3, 0.2e-3};
  const std::vector<double> top = {1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3};
  const DepositProfile p = depositProfile(x, y, z, top, 1.0e-3);
  ASSERT_EQ(p.r_m.size(), 3u);
  EXPECT_DOUBLE_EQ(p.bin_width_m, 1.0e-3);
  EXPECT_DOUBLE_EQ(p.r_m[0], 0.5e-3);
  EXPECT_DOUBLE_EQ(p.r_m[2], 2.5e-3);
  EXPECT_EQ(p.count[0], 2);
  EXPECT_EQ(p.count[1], 0);
  EXPECT_EQ(p.count[2], 2);
  EXPECT_DOUBLE_EQ(p.h_m[0], 5.0e-3);
  EXPECT_DOUBLE_EQ(p.h_m[1], 0.0);
  EXPECT_DOUBLE_EQ(p.h_m[2], 1.5e-3);
}

TEST(DepositProfile, ConicalPileGivesALinearSurface) {
  // One grain column every 2 mm along x with top at H - r: the profile reproduces the cone's slope.
  std::vector<double> x, y, z, top;
  for (int k = 0; k < 10; ++k) {
    for (int layer = 0; layer <= 9 - k; ++layer) {
      x.push_back((2 * k + 1) * 1.0e-3);
      y.push_back(0.0);
      z.push_back((2 * layer + 1) * 1.0e-3);
      top.push_back(1.0e-3);
    }
  }
  const DepositProfile p = depositProfile(x, y, z, top, 2.0e-3);
  ASSERT_EQ(p.h_m.size(), 10u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_NEAR(p.h_m[k], 2.0e-3 * (10 - k), 1e-15) << k;
    EXPECT_EQ(p.count[k], 10 - k);
  }
}

TEST(DepositProfile, BadInputGivesAnEmptyProfile) {
  EXPECT_TRUE(depositProfile({}, {}, {}, {}, 1e-3).h_m.empty());
  EXPECT_TRUE(depositProfile({1e-3}, {0.0}, {0.0}, {1e-3}, 0.0).h_m.empty());
  EXPECT_TRUE(depositProfile({1e-3}, {0.0, 1.0}, {0.0}, {1e-3}, 1e-3).h_m.empty());
}

}  // namespace
}  // namespace runout::analysis
