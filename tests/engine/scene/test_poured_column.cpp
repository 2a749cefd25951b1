// The poured sphere column (engine/src/scene/poured_column.cpp, docs/engine.md 10.1): a small column is
// poured, trimmed and settled; the test checks that it is at the asked height to within a grain, denser
// than the lattice build, inside the tube, overlap-free beyond the settled elastic overlaps, and the same
// on a second build (deterministic).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "engine/scene/column.h"

namespace runout::engine {
namespace {

ColumnDef smallPoured() {
  ColumnDef def;
  def.model = GrainShape::kSphere;
  def.sphere_build = SphereBuild::kPoured;
  def.d_m = 0.002;
  def.polydispersity = 0.2;
  def.R_i_m = 2.5 * def.d_m;
  def.H_i_m = 2.0 * def.R_i_m;
  def.seed = 5;
  return def;
}

TEST(PouredColumn, SettlesToTheAskedHeightDenserThanTheLattice) {
  const ColumnDef def = smallPoured();
  const ColumnScene s = buildColumn(def);
  const ColumnBuildInfo& info = s.info;
  const World& w = s.world;
  std::printf(
      "[measured] poured R_i/d 2.5 alpha 2: %d grains (cloud %d, trimmed %d), H_i %.3f d (asked %.3f d), "
      "solid fraction %.3f, pour %.3f s simulated in %lld steps\n",
      info.n_grains, info.n_poured, info.n_trimmed, info.H_i_m / def.d_m, def.H_i_m / def.d_m,
      info.solid_fraction, info.pour_time_s, static_cast<long long>(info.pour_steps));
  ASSERT_TRUE(info.build_error.empty()) << info.build_error;
  ASSERT_EQ(info.n_grains, w.size());
  // The cloud was sized to overfill: the trim must have removed grains, or the height is not the asked one.
  EXPECT_GT(info.n_trimmed, 0);
  EXPECT_GT(info.poured_top_m, def.H_i_m);
  // Within one grain diameter of the asked height, and never above it (the trim cuts at H_i).
  EXPECT_LE(info.H_i_m, def.H_i_m + 1e-4 * def.d_m);
  EXPECT_GT(info.H_i_m, def.H_i_m - def.d_m);
  // A tube 5 grains wide is wall-dominated: measured 0.51 poured (0.23 for the lattice build); the
  // R_i/d = 5 acceptance column reaches more (docs/engine.md 10.1).
  EXPECT_GT(info.solid_fraction, 0.45);
  EXPECT_LT(info.solid_fraction, 0.66);
  ColumnDef lattice = def;
  lattice.sphere_build = SphereBuild::kLattice;
  const ColumnScene l = buildColumn(lattice);
  std::printf("[measured] lattice build of the same column: %d grains, solid fraction %.3f\n",
              l.info.n_grains, l.info.solid_fraction);
  EXPECT_GT(info.solid_fraction, l.info.solid_fraction + 0.05);
  // At rest and inside the tube: no grain outside R_i, none below the floor, overlaps elastic only.
  double worst_overlap = 0.0;
  for (int i = 0; i < w.size(); ++i) {
    EXPECT_EQ(w.v[i].norm(), 0.0);
    EXPECT_LE(std::hypot(w.x[i].x(), w.x[i].y()) + w.radius[i], def.R_i_m + 0.05 * def.d_m) << "grain " << i;
    EXPECT_GT(w.x[i].z() - w.radius[i], -0.05 * def.d_m) << "grain " << i;
    for (int j = 0; j < i; ++j) {
      const double ov = w.radius[i] + w.radius[j] - (w.x[i] - w.x[j]).norm();
      worst_overlap = std::max(worst_overlap, ov);
    }
  }
  // The weight of the column over k_n: m g n_layers / k_n ~ 1e-4 g * 5 / 4e3, far below 1 % of d.
  EXPECT_LT(worst_overlap, 0.01 * def.d_m);
  // Deterministic: the same def gives the same column.
  const ColumnScene again = buildColumn(def);
  ASSERT_EQ(again.world.size(), w.size());
  for (int i = 0; i < w.size(); ++i) ASSERT_EQ(again.world.x[i], w.x[i]) << "grain " << i;
}

TEST(PouredColumn, RunReleasesTheSettledColumn) {
  ColumnDef def = smallPoured();
  def.H_i_m = 1.0 * def.R_i_m;
  def.t_max_s = 0.02;
  const ColumnRun run = runColumn(def);
  ASSERT_NE(run.status, RunStatus::kFailed) << run.message;
  // The run's stop rule and progress estimates use the settled height, and the grains start at rest.
  EXPECT_GT(run.scene.info.H_i_m, 0.0);
  EXPECT_GT(run.released_potential_J, 0.0);
}

// The acceptance column (R_i/d = 5, alpha = 2, d = 2 mm +- 10 %): about a minute, so not in the
// suite; run with --gtest_also_run_disabled_tests --gtest_filter='*Acceptance*' (docs/engine.md 10.1 has
// the numbers).
TEST(PouredColumn, DISABLED_AcceptanceColumn) {
  ColumnDef def = smallPoured();
  def.R_i_m = 5.0 * def.d_m;
  def.H_i_m = 2.0 * def.R_i_m;
  for (std::uint64_t seed : {1, 2, 3}) {
    def.seed = seed;
    const ColumnScene s = buildColumn(def);
    const ColumnBuildInfo& info = s.info;
    const double alpha = info.H_i_m / def.R_i_m;
    std::printf(
        "[measured] poured R_i/d 5 alpha 2 seed %llu: %d grains (cloud %d, trimmed %d), settled alpha "
        "%.4f, solid fraction %.4f, pour %.3f s in %lld steps\n",
        static_cast<unsigned long long>(seed), info.n_grains, info.n_poured, info.n_trimmed, alpha,
        info.solid_fraction, info.pour_time_s, static_cast<long long>(info.pour_steps));
    EXPECT_TRUE(info.build_error.empty()) << info.build_error;
    EXPECT_GE(info.n_grains, 800);
    EXPECT_LE(info.n_grains, 950);
    EXPECT_GE(info.solid_fraction, 0.55);
    EXPECT_NEAR(alpha, 2.0, 0.1);
  }
}

}  // namespace
}  // namespace runout::engine
