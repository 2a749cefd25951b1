// Grain sleeping (SolverParams::sleep_speed_m_s, docs/engine.md 14): a grain slow for sleep_time_s is
// frozen and skipped, a moving neighbour that touches it wakes it, removing the tube wakes everyone,
// and a column run with sleeping ends where the same run without it ends.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/contact/contact_law.h"
#include "engine/scene/column.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;     // grain size [m]
constexpr double kRho = 2650.0;  // [kg/m^3]
constexpr double kKn = 4000.0;   // [N/m]

SolverParams params(double m, double e, double mu, double sleep_speed) {
  ContactMaterial mat;
  mat.k_n = kKn;
  mat.k_t = 0.5 * kKn;
  mat.zeta = e < 1.0 ? dampingRatioForRestitution(e) : 0.0;
  mat.mu = mu;
  SolverParams p;
  p.dt_s = 0.05 * std::sqrt(m / kKn);
  p.grain_grain = mat;
  p.grain_floor = mat;
  p.grain_tube = mat;
  p.sleep_speed_m_s = sleep_speed;
  p.sleep_time_s = 0.01;
  return p;
}

// A sphere resting on the floor falls asleep after sleep_time_s and then does not move at all; a
// sphere sliding on the floor faster than the threshold never does.
TEST(Sleep, ARestingGrainFallsAsleepAndAMovingOneDoesNot) {
  World w;
  w.shape = GrainShape::kSphere;
  const double r = 0.5 * kD;
  addSphereGrain(w, r, kRho, Vec3(0, 0, r));
  addSphereGrain(w, r, kRho, Vec3(5 * kD, 0, r));
  const double m = w.mass[0];
  w.x[0].z() = w.x[1].z() = r - m * kGravity / kKn;  // equilibrium overlap
  w.v[1] = Vec3(0.05, 0, 0);                         // frictionless floor: it slides on
  Solver solver(w, params(m, 0.5, 0.0, 1e-4));
  while (solver.time() < 0.005) ASSERT_TRUE(solver.step());
  EXPECT_FALSE(solver.asleep(0)) << "asleep before sleep_time_s";
  while (solver.time() < 0.02) ASSERT_TRUE(solver.step());
  ASSERT_TRUE(solver.asleep(0));
  EXPECT_FALSE(solver.asleep(1));
  const Vec3 x0 = w.x[0];
  while (solver.time() < 0.05) ASSERT_TRUE(solver.step());
  EXPECT_EQ(w.x[0], x0);
  EXPECT_EQ(w.v[0], Vec3::Zero());
  EXPECT_EQ(solver.stats().asleep, 1);
  EXPECT_NEAR(w.v[1].x(), 0.05, 1e-9);
}

// Head-on elastic collision of equal spheres on a frictionless floor: the struck sphere, asleep, must
// wake and take the striker's velocity (exchange of velocities), as it does without sleeping.
TEST(Sleep, ASleeperStruckByAMovingGrainWakesAndTakesItsMomentum) {
  double v_struck[2] = {0, 0};
  for (int sleeping = 0; sleeping < 2; ++sleeping) {
    World w;
    w.shape = GrainShape::kSphere;
    const double r = 0.5 * kD;
    addSphereGrain(w, r, kRho, Vec3(0, 0, r));
    addSphereGrain(w, r, kRho, Vec3(-2 * r - 3e-3, 0, r));
    const double m = w.mass[0];
    w.x[0].z() = w.x[1].z() = r - m * kGravity / kKn;
    w.v[1] = Vec3(0.1, 0, 0);  // at the resting sphere: contact at t = 0.03 s, after it fell asleep
    Solver solver(w, params(m, 1.0, 0.0, sleeping ? 1e-4 : 0.0));
    while (solver.time() < 0.025) ASSERT_TRUE(solver.step());
    EXPECT_EQ(solver.asleep(0), sleeping == 1);
    EXPECT_FALSE(solver.asleep(1));
    while (solver.time() < 0.06) ASSERT_TRUE(solver.step());
    EXPECT_FALSE(solver.asleep(0));
    if (sleeping) {
      EXPECT_GE(solver.stats().wakes, 1);
    }
    v_struck[sleeping] = w.v[0].x();
    std::printf("[measured] sleeping %d: struck sphere v = %.6f m/s, striker v = %.6f m/s\n", sleeping,
                w.v[0].x(), w.v[1].x());
    EXPECT_NEAR(w.v[0].x(), 0.1, 2e-3);
    EXPECT_NEAR(w.v[1].x(), 0.0, 2e-3);
  }
  // The sleeper is held for one step of the contact (it wakes the step after): a difference of order
  // dt / contact duration (~2 %) at most.
  EXPECT_NEAR(v_struck[1], v_struck[0], 2e-3);
}

// Grains asleep inside the tube would hang in the air once it goes: removing it wakes every grain.
TEST(Sleep, RemovingTheTubeWakesEveryGrain) {
  ColumnDef def;
  def.model = GrainShape::kSphere;
  def.d_m = kD;
  def.R_i_m = 2.5 * kD;
  def.H_i_m = 4 * kD;
  def.sleep_speed_m_s = 1e-3 * std::sqrt(kGravity * kD);
  ColumnScene scene = buildColumn(def);
  World& w = scene.world;
  Solver solver(w, scene.params);
  while (solver.time() < 0.15) ASSERT_TRUE(solver.step()) << solver.failure().message;
  std::printf("[measured] settled in the tube: %lld of %d asleep\n",
              static_cast<long long>(solver.stats().asleep), w.size());
  ASSERT_GT(solver.stats().asleep, w.size() / 2) << "the settled column should mostly sleep";
  solver.removeTube();
  for (int i = 0; i < w.size(); ++i) EXPECT_FALSE(solver.asleep(i)) << i;
  ASSERT_TRUE(solver.step());
  EXPECT_EQ(solver.stats().asleep, 0);
}

// The same column with and without sleeping: the run-out front and the final height agree within a
// small fraction of a grain, the sleeper share is substantial, and the energy account still closes.
TEST(Sleep, AColumnEndsWhereItEndsWithoutSleeping) {
  ColumnDef def;
  def.model = GrainShape::kSphere;
  def.d_m = kD;
  def.R_i_m = 3 * kD;
  def.H_i_m = 12 * kD;
  RecordDef rec;
  rec.series_interval_s = 0.005;
  auto extent = [](const World& w, double& r_max, double& z_max) {
    r_max = z_max = 0;
    for (int i = 0; i < w.size(); ++i) {
      r_max = std::max(r_max, std::hypot(w.x[i].x(), w.x[i].y()));
      z_max = std::max(z_max, w.x[i].z());
    }
  };
  const ColumnRun plain = runColumn(def, {}, 1.0, rec);
  def.sleep_speed_m_s = 1e-3 * std::sqrt(kGravity * kD);
  const ColumnRun slept = runColumn(def, {}, 1.0, rec);
  ASSERT_EQ(plain.status, RunStatus::kAtRest) << plain.message;
  ASSERT_EQ(slept.status, RunStatus::kAtRest) << slept.message;
  double r0, z0, r1, z1;
  extent(plain.scene.world, r0, z0);
  extent(slept.scene.world, r1, z1);
  const double share = static_cast<double>(slept.stats.sleeping_grain_steps) /
                       (static_cast<double>(slept.scene.world.size()) * slept.steps);
  double max_dx = 0.0;  // grain by grain: the same grains, the same build
  ASSERT_EQ(slept.scene.world.size(), plain.scene.world.size());
  for (int i = 0; i < plain.scene.world.size(); ++i)
    max_dx = std::max(max_dx, (slept.scene.world.x[i] - plain.scene.world.x[i]).norm());
  const auto& s = slept.record.series;
  ASSERT_GE(s.size(), 2u);
  auto total = [](const SeriesSample& e) {
    return e.ke_trans_J + e.ke_rot_J + e.potential_J + e.elastic_J + e.dissipated_damping_J +
           e.dissipated_friction_J + e.dissipated_rolling_J;
  };
  const double released = s.front().potential_J - s.back().potential_J;
  std::printf(
      "[measured] %d spheres: front %.4f vs %.4f d, top %.4f vs %.4f d, halt %.3f vs %.3f s, steps %lld vs "
      "%lld, asleep share %.3f, wakes %lld, largest displacement difference %.3e d, budget drift %.2e of the "
      "released energy\n",
      slept.scene.world.size(), r1 / kD, r0 / kD, z1 / kD, z0 / kD, slept.halt_time_s, plain.halt_time_s,
      static_cast<long long>(slept.steps), static_cast<long long>(plain.steps), share,
      static_cast<long long>(slept.stats.wakes), max_dx / kD,
      (total(s.back()) - total(s.front())) / released);
  EXPECT_NEAR(r1, r0, 0.5 * kD);
  EXPECT_NEAR(z1, z0, 0.5 * kD);
  EXPECT_GT(share, 0.1);
  EXPECT_NEAR(total(s.back()), total(s.front()), 1e-2 * released);
}

}  // namespace
}  // namespace runout::engine
