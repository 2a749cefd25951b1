// Golden trajectories: a small Voronoi and a small sphere column, stepped a fixed number of steps from a
// fixed, perturbed start (settling in the tube, then the tube removed), and the final state hashed. The
// hashes are stored here, so a change in any bit of any position, orientation, velocity or angular
// momentum of any grain fails the test: refactoring the step must be bitwise neutral, and a commit that
// changes a hash on purpose says why (docs/engine.md, "Golden trajectories").
//
// The bits mean something only because the build pins the arithmetic: -ffp-contract=off and no
// fast-math (top CMakeLists.txt), so no compiler may fuse a*b+c differently from one build to the next.
// A different libm (std::sqrt is exact; std::sin, std::cos of the rotation sub-steps are not required
// to be) could still change them; the hashes were taken with Debian 12's glibc and GCC 12 on x86-64.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstring>

#include "engine/scene/column.h"
#include "golden.h"
#include "golden_hashes.h"

namespace runout::engine {
namespace {

void expectHash(const GoldenRun& run, std::uint64_t expected, const char* what) {
  std::printf("[measured] %s: %d grains, %d steps, hash 0x%016llxull\n", what, run.grains, run.steps,
              static_cast<unsigned long long>(run.hash));
  ASSERT_TRUE(run.ok) << what << ": " << run.message;
  EXPECT_GT(run.contacts, 0) << what << ": the grains must touch, or the hash would not pin the contact law";
  EXPECT_EQ(run.hash, expected) << what << ": the trajectory changed (got 0x" << std::hex << run.hash << ")";
}

TEST(GoldenTrajectory, Voronoi) {
  expectHash(runGolden(goldenVoronoi()), kVoronoiHash, "Voronoi golden column");
}

TEST(GoldenTrajectory, VoronoiPatch) {
  expectHash(runGolden(goldenVoronoiPatch()), kVoronoiPatchHash,
             "Voronoi golden column, contact_model patch");
}

TEST(GoldenTrajectory, Spheres) {
  expectHash(runGolden(goldenSpheres()), kSphereHash, "sphere golden column");
}

TEST(GoldenTrajectory, SpheresSleeping) {
  GoldenCase c = goldenSpheres();
  c.scene.params.sleep_speed_m_s = 0.02;
  c.scene.params.sleep_time_s = 5e-4;
  const GoldenRun run = runGolden(c);
  EXPECT_GT(run.sleeping_grain_steps, 0) << "no grain fell asleep: the sleep path is not pinned";
  expectHash(run, kSphereSleepHash, "sphere golden column, sleeping on");
}

// Energy bookkeeping must not change the trajectory: same hash with track_energy on.
TEST(GoldenTrajectory, EnergyTrackingDoesNotChangeTheTrajectory) {
  GoldenCase c = goldenSpheres();
  c.scene.params.track_energy = true;
  c.account = true;
  expectHash(runGolden(c), kSphereHash, "sphere golden column, energy account on");
  GoldenCase v = goldenVoronoi();
  v.scene.params.track_energy = true;
  v.account = true;
  expectHash(runGolden(v), kVoronoiHash, "Voronoi golden column, energy account on");
}

}  // namespace
}  // namespace runout::engine
