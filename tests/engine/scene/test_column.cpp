// The column run (engine/scene/column.h): bitwise determinism of a tiny collapse for both grain models,
// and the numerical guard that stops a run whose time step or stiffness cannot hold the grains
// (docs/engine.md 9: a clear error naming the grain and the step, never NaN reported as a result).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <regex>
#include <string>

#include "engine/scene/column.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;

ColumnDef tinyColumn(GrainShape model) {
  ColumnDef def;
  def.model = model;
  def.d_m = kD;
  def.R_i_m = 2.5 * kD;
  def.H_i_m = 2.0 * def.R_i_m;
  def.t_max_s = 0.01;
  def.sphero_radius_m = 0.05 * kD;
  def.seed = 3;
  return def;
}

bool bitwiseEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expectBitwiseIdentical(const ColumnRun& a, const ColumnRun& b, const char* what) {
  ASSERT_EQ(a.status, b.status) << what;
  ASSERT_EQ(a.steps, b.steps) << what;
  const World& wa = a.scene.world;
  const World& wb = b.scene.world;
  ASSERT_EQ(wa.size(), wb.size()) << what;
  int differing = 0;
  for (int i = 0; i < wa.size(); ++i) {
    bool same = true;
    for (int k = 0; k < 3; ++k) same &= bitwiseEqual(wa.x[i][k], wb.x[i][k]);
    for (int k = 0; k < 4; ++k) same &= bitwiseEqual(wa.q[i].coeffs()[k], wb.q[i].coeffs()[k]);
    for (int k = 0; k < 3; ++k) same &= bitwiseEqual(wa.v[i][k], wb.v[i][k]);
    if (!same) ++differing;
  }
  EXPECT_EQ(differing, 0) << what << ": grains whose final state differs between two identical runs";
}

void runTwice(GrainShape model, const char* what) {
  const ColumnDef def = tinyColumn(model);
  const ColumnRun a = runColumn(def);
  const ColumnRun b = runColumn(def);
  std::printf("[measured] %s: %d grains, %lld steps, status %s, wall %.3f s + %.3f s\n", what,
              a.scene.world.size(), static_cast<long long>(a.steps), runStatusName(a.status), a.wall_s,
              b.wall_s);
  ASSERT_GT(a.scene.world.size(), 10) << what;
  ASSERT_EQ(a.status, RunStatus::kTimeLimit) << what << ": " << a.message;
  // The grains must have moved, or identical results would say nothing.
  EXPECT_GT(a.final_kinetic_J, 0.0) << what;
  expectBitwiseIdentical(a, b, what);
}

TEST(ColumnDeterminism, SpheresBitwiseIdentical) { runTwice(GrainShape::kSphere, "sphere column"); }

TEST(ColumnDeterminism, VoronoiBitwiseIdentical) {
  runTwice(GrainShape::kSpheroPolyhedron, "Voronoi column");
}

// The failure message must name a step and a grain, and the final state must not pass as a result.
void expectFailedWithReason(const ColumnRun& run, const char* what) {
  std::printf("[measured] %s: status %s after %lld steps, message: %s\n", what, runStatusName(run.status),
              static_cast<long long>(run.steps), run.message.c_str());
  ASSERT_EQ(run.status, RunStatus::kFailed) << what << ": " << run.message;
  EXPECT_TRUE(std::regex_search(run.message, std::regex("step [0-9]+"))) << run.message;
  EXPECT_TRUE(std::regex_search(run.message, std::regex("grain [0-9]+"))) << run.message;
  EXPECT_NE(run.status, RunStatus::kAtRest);
}

// dt = 5 sqrt(m_min / k_n): omega dt far beyond the Verlet stability limit of 2.
TEST(NumericalGuard, AbsurdTimeStepFails) {
  ColumnDef def = tinyColumn(GrainShape::kSphere);
  def.dt_safety = 5.0;
  def.t_max_s = 0.5;
  expectFailedWithReason(runColumn(def), "sphere column, dt_safety = 5");
}

// k_n = 1e-4 N/m: the springs cannot carry the grains' weight, the overlaps grow past the limit.
TEST(NumericalGuard, TinyStiffnessFails) {
  ColumnDef def = tinyColumn(GrainShape::kSphere);
  def.k_n_N_m = 1e-4;
  def.t_max_s = 0.5;
  expectFailedWithReason(runColumn(def), "sphere column, k_n = 1e-4 N/m");
}

}  // namespace
}  // namespace runout::engine
