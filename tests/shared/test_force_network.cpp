#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "shared/analysis/force_network.h"

namespace runout::analysis {
namespace {

constexpr double kD = 2e-3;     // grain size [m]
constexpr double kRi = 5 * kD;  // column radius [m]

// Grains on a cubic lattice of spacing d inside r <= 4.5 d, centres at z = (m + 1/2) d, m = 0..9, with links
// between nearest neighbours. strong(a, b, horizontal) picks the links that get f = 10 N; the rest get 1 N.
struct Lattice {
  std::vector<double> x, y, z;
  std::vector<ForceLink> links;
  std::vector<int> gx, gy, gm;
};

Lattice lattice(const std::function<bool(const Lattice&, int, int, bool)>& strong) {
  Lattice L;
  for (int m = 0; m < 10; ++m)
    for (int i = -4; i <= 4; ++i)
      for (int j = -4; j <= 4; ++j) {
        if (i * i + j * j > 20) continue;  // r <= 4.47 d
        L.x.push_back(i * kD);
        L.y.push_back(j * kD);
        L.z.push_back((m + 0.5) * kD);
        L.gx.push_back(i);
        L.gy.push_back(j);
        L.gm.push_back(m);
      }
  const int n = static_cast<int>(L.x.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b) {
      const int dx = L.gx[b] - L.gx[a], dy = L.gy[b] - L.gy[a], dm = L.gm[b] - L.gm[a];
      if (dx * dx + dy * dy + dm * dm != 1) continue;
      L.links.push_back({a, b, strong(L, a, b, dm == 0) ? 10.0 : 1.0});
    }
  return L;
}

TEST(StrongNetwork, FullLayersBelowAndHalfAboveGiveTheFullHeight) {
  // Horizontal links strong everywhere in layers 0..3; above, only on the x > 0 side (up to layer 7), which
  // reaches sectors 7, 0 (and 1, 6) but never 2..5.
  const Lattice L = lattice([](const Lattice& L, int a, int b, bool horizontal) {
    if (!horizontal) return false;
    if (L.gm[a] <= 3) return true;
    return L.gm[a] <= 7 && L.gx[a] > 0 && L.gx[b] > 0;
  });
  const StrongNetwork s = strongForceNetwork(L.links, L.x, L.y, L.z, kRi, kD);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_EQ(s.n_links, static_cast<int>(L.links.size()));
  EXPECT_GT(s.n_strong, 0);
  EXPECT_LT(s.n_strong, s.n_links);
  EXPECT_GT(s.mean_force_N, 1.0);
  EXPECT_LT(s.mean_force_N, 10.0);
  ASSERT_EQ(s.layer_spanned.size(), 10u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(s.layer_spanned[k], k <= 3) << k;
    EXPECT_NEAR(s.layer_z_m[k], k * kD, 1e-15);
  }
  EXPECT_NEAR(s.h_s_m, 4 * kD, 1e-15);
  EXPECT_NEAR(s.strong_top_m, 7.5 * kD, 1e-15);
}

TEST(StrongNetwork, AGapLayerStopsTheRegion) {
  // Every horizontal link strong except in layer 2: layers above 2 are spanned again but h_s stops at 2 d.
  const Lattice L =
      lattice([](const Lattice& L, int a, int, bool horizontal) { return horizontal && L.gm[a] != 2; });
  const StrongNetwork s = strongForceNetwork(L.links, L.x, L.y, L.z, kRi, kD);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(s.layer_spanned[1]);
  EXPECT_FALSE(s.layer_spanned[2]);
  EXPECT_TRUE(s.layer_spanned[3]);
  EXPECT_TRUE(s.layer_spanned[9]);
  EXPECT_NEAR(s.h_s_m, 2 * kD, 1e-15);
  EXPECT_NEAR(s.strong_top_m, 9.5 * kD, 1e-15);
}

TEST(StrongNetwork, VerticalLinksCountInBothLayersTheyCross) {
  // Only vertical links from layer 0 to layer 1 are strong: each lies half in layer 0 and half in layer 1,
  // so both layers are spanned, and h_s is capped by the highest strong centre (1.5 d), not the layer top.
  const Lattice L =
      lattice([](const Lattice& L, int a, int, bool horizontal) { return !horizontal && L.gm[a] == 0; });
  const StrongNetwork s = strongForceNetwork(L.links, L.x, L.y, L.z, kRi, kD);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(s.layer_spanned[0]);
  EXPECT_TRUE(s.layer_spanned[1]);
  EXPECT_FALSE(s.layer_spanned[2]);
  EXPECT_NEAR(s.h_s_m, 1.5 * kD, 1e-15);
  // Half layers: the same links are in layers 0..2 of thickness d/2 (z from 0.5 d to 1.5 d), none in 3.
  StrongNetworkSettings half;
  half.layer_m = 0.5 * kD;
  const StrongNetwork h = strongForceNetwork(L.links, L.x, L.y, L.z, kRi, kD, half);
  EXPECT_FALSE(h.layer_spanned[0]);  // [0, d/2): below every centre
  EXPECT_FALSE(h.h_s_m > 0.0);
  EXPECT_TRUE(h.layer_spanned[1] && h.layer_spanned[2]);
  EXPECT_FALSE(h.layer_spanned[3]);
}

TEST(StrongNetwork, ARingAlongTheWallNeedsTheCentreToo) {
  // Strong horizontal links only where both ends have r >= 3 d: every sector of the rim, but not the middle.
  const Lattice L = lattice([](const Lattice& L, int a, int b, bool horizontal) {
    auto r2 = [&](int g) { return L.gx[g] * L.gx[g] + L.gy[g] * L.gy[g]; };
    return horizontal && r2(a) >= 9 && r2(b) >= 9;
  });
  const StrongNetwork s = strongForceNetwork(L.links, L.x, L.y, L.z, kRi, kD);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_FALSE(s.layer_spanned[0]);
  EXPECT_EQ(s.h_s_m, 0.0);
  EXPECT_NEAR(s.strong_top_m, 9.5 * kD, 1e-15);
  StrongNetworkSettings rim_only;
  rim_only.require_centre = false;
  const StrongNetwork r = strongForceNetwork(L.links, L.x, L.y, L.z, kRi, kD, rim_only);
  EXPECT_NEAR(r.h_s_m, 9.5 * kD, 1e-15);
  // A band too thin to hold any centre (r >= 4.9 d) is touched by no link.
  StrongNetworkSettings thin = rim_only;
  thin.wall_band_m = 0.1 * kD;
  EXPECT_EQ(strongForceNetwork(L.links, L.x, L.y, L.z, kRi, kD, thin).h_s_m, 0.0);
}

TEST(StrongNetwork, OneChordCoversTheSectorsItCrosses) {
  // Grains 0 and 1 at r = 4 d, azimuth -60 and +60 degrees, z = d/2: their chord runs along x = 2 d, and its
  // parts in the annulus r >= 3.5 d lie at azimuth [55.1, 60] and [-60, -55.1] degrees. Grains 2 and 3 carry
  // a weak link so that <f> sits between the two forces.
  const double c = std::cos(std::numbers::pi / 3), sn = std::sin(std::numbers::pi / 3);
  const std::vector<double> x = {4 * kD * c, 4 * kD * c, 0.0, kD};
  const std::vector<double> y = {-4 * kD * sn, 4 * kD * sn, 0.0, 0.0};
  const std::vector<double> z = {0.5 * kD, 0.5 * kD, 0.5 * kD, 0.5 * kD};
  StrongNetworkSettings sectors2;
  sectors2.sectors = 2;  // [0, 180) and [180, 360) degrees: the chord touches both
  sectors2.require_centre = false;
  const std::vector<ForceLink> links = {{0, 1, 5.0}, {2, 3, 1.0}};
  const StrongNetwork s = strongForceNetwork(links, x, y, z, kRi, kD, sectors2);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_EQ(s.n_strong, 1);
  EXPECT_TRUE(s.layer_spanned[0]);
  StrongNetworkSettings sectors3 = sectors2;
  sectors3.sectors = 3;  // sector [120, 240) degrees is missed
  EXPECT_FALSE(strongForceNetwork(links, x, y, z, kRi, kD, sectors3).layer_spanned[0]);
  // The chord passes 2 d from the axis: it reaches a centre disc of radius 2.01 d but not 1.99 d.
  StrongNetworkSettings centre = sectors2;
  centre.require_centre = true;
  centre.centre_radius_m = 2.01 * kD;
  EXPECT_TRUE(strongForceNetwork(links, x, y, z, kRi, kD, centre).layer_spanned[0]);
  centre.centre_radius_m = 1.99 * kD;
  EXPECT_FALSE(strongForceNetwork(links, x, y, z, kRi, kD, centre).layer_spanned[0]);
}

TEST(StrongNetwork, ATiltedLinkCountsOnlyWithItsPartInEachLayer) {
  // A strong link from the axis at z = d/2 to r = 4 d at z = 3/2 d: its part in layer 0 runs from r = 0 to 2
  // d (centre, no rim), its part in layer 1 from 2 d to 4 d (rim, no centre). One sector, so the rim is one
  // test.
  const std::vector<double> x = {0.0, 4 * kD, -kD, -2 * kD}, y(4, 0.0),
                            z = {0.5 * kD, 1.5 * kD, 0.5 * kD, 0.5 * kD};
  const std::vector<ForceLink> links = {{0, 1, 5.0}, {2, 3, 1.0}};
  StrongNetworkSettings one;
  one.sectors = 1;
  const StrongNetwork s = strongForceNetwork(links, x, y, z, kRi, kD, one);
  ASSERT_TRUE(s.ok) << s.message;
  ASSERT_EQ(s.layer_spanned.size(), 2u);
  EXPECT_FALSE(s.layer_spanned[0]);
  EXPECT_FALSE(s.layer_spanned[1]);
  one.require_centre = false;
  const StrongNetwork r = strongForceNetwork(links, x, y, z, kRi, kD, one);
  EXPECT_FALSE(r.layer_spanned[0]);
  EXPECT_TRUE(r.layer_spanned[1]);
  EXPECT_EQ(r.h_s_m, 0.0);
}

TEST(StrongNetwork, MergesFeatureSpringsPerPairAndIgnoresWalls) {
  const std::vector<double> x = {0.0, kD, 2 * kD, 3 * kD}, y(4, 0.0), z(4, 0.5 * kD);
  // Pair {0, 1} has two feature springs of 6 N (listed both ways): merged to 12 N. Mean (12 + 5 + 5) / 3.
  // The 100 N floor contact is not in the mean.
  const std::vector<ForceLink> links = {{0, 1, 6.0}, {1, 0, 6.0}, {1, 2, 5.0}, {2, 3, 5.0}, {3, -1, 100.0}};
  const StrongNetwork s = strongForceNetwork(links, x, y, z, kRi, kD);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_EQ(s.n_links, 3);
  EXPECT_EQ(s.n_walls, 1);
  EXPECT_NEAR(s.mean_force_N, 22.0 / 3.0, 1e-12);
  EXPECT_EQ(s.n_strong, 1);
  // Equal forces: nothing is strictly above the mean.
  const StrongNetwork e = strongForceNetwork({{0, 1, 2.0}, {1, 2, 2.0}}, x, y, z, kRi, kD);
  ASSERT_TRUE(e.ok);
  EXPECT_EQ(e.n_strong, 0);
  EXPECT_EQ(e.h_s_m, 0.0);
  EXPECT_EQ(e.strong_top_m, 0.0);
}

TEST(StrongNetwork, EmptyWallsOnlyAndBadInputFailWithAMessage) {
  const std::vector<double> x = {0.0, kD}, y(2, 0.0), z(2, 0.5 * kD);
  const StrongNetwork empty = strongForceNetwork({}, x, y, z, kRi, kD);
  EXPECT_FALSE(empty.ok);
  EXPECT_FALSE(empty.message.empty());
  EXPECT_EQ(empty.h_s_m, 0.0);
  const StrongNetwork walls = strongForceNetwork({{0, -1, 3.0}, {1, -2, 1.0}}, x, y, z, kRi, kD);
  EXPECT_FALSE(walls.ok);
  EXPECT_EQ(walls.n_walls, 2);
  EXPECT_EQ(walls.h_s_m, 0.0);
  EXPECT_FALSE(strongForceNetwork({{0, 2, 1.0}}, x, y, z, kRi, kD).ok);
  EXPECT_FALSE(strongForceNetwork({{1, 1, 1.0}}, x, y, z, kRi, kD).ok);
  EXPECT_FALSE(strongForceNetwork({{0, 1, 1.0}}, x, y, z, 0.0, kD).ok);
  EXPECT_FALSE(strongForceNetwork({{0, 1, 1.0}}, x, {0.0}, z, kRi, kD).ok);
}

}  // namespace
}  // namespace runout::analysis
