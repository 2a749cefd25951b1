// Per-grain Verlet rebuilds (engine/src/broad/verlet_list.h): a grain that moved past half its skin is
// re-listed alone, against the other grains' reference configurations. The lists then differ from those
// of a full rebuild only by pairs that cannot touch, so the trajectory must be bit for bit the one of a
// solver that rebuilds every list at every step (the strictest list there is). A contact the partial
// lists missed, or a history they dropped, changes the bits.
//
// The scenes are the golden columns with only every sixth grain kicked: the others sit nearly still, so
// most rebuilds re-list a few grains (the test requires that they did). The same on 3 threads.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>

#include "../step/golden.h"

namespace runout::engine {
namespace {

/// Kick every sixth grain only (golden.h's kick), the others start at rest.
void perturbFew(World& w) {
  for (int i = 0; i < w.size(); ++i) {
    w.v[i].setZero();
    w.L[i].setZero();
    if (i % 6 != 0) continue;
    w.v[i] = goldenKick(i);
    const Vec3 k = goldenKick(i + 5);
    w.L[i] = Vec3(k.x() * w.inertia[i].x(), k.y() * w.inertia[i].y(), k.z() * w.inertia[i].z()) * 200.0;
  }
}

struct Outcome {
  std::uint64_t hash = 0;
  SolverStats stats;
  bool ok = false;
};

Outcome run(GoldenCase c, bool rebuild_every_step, int threads = 1) {
  perturbFew(c.scene.world);
  c.scene.params.threads = threads;
  Solver solver(c.scene.world, c.scene.params);
  Outcome o;
  for (int k = 0; k < c.settle_steps; ++k) {
    if (rebuild_every_step) solver.invalidateLists();
    if (!solver.step()) return o;
  }
  o.ok = true;
  o.stats = solver.stats();
  o.hash = stateHash(c.scene.world);
  return o;
}

void expectSameBits(GoldenCase c, const char* what) {
  const Outcome partial = run(c, false);
  const Outcome full = run(c, true);
  const Outcome threaded = run(c, false, 3);  // the partial search and features in parallel blocks
  ASSERT_TRUE(partial.ok && full.ok && threaded.ok) << what;
  std::printf(
      "[measured] %s: %lld rebuilds, %lld partial, %lld grains re-listed; hash 0x%016llx vs 0x%016llx "
      "(every step rebuilt)\n",
      what, static_cast<long long>(partial.stats.rebuilds),
      static_cast<long long>(partial.stats.partial_rebuilds),
      static_cast<long long>(partial.stats.relisted_grains), static_cast<unsigned long long>(partial.hash),
      static_cast<unsigned long long>(full.hash));
  EXPECT_GT(partial.stats.partial_rebuilds, 0) << what << ": no partial rebuild, nothing was tested";
  EXPECT_GT(partial.stats.active_contacts, 0) << what;
  EXPECT_GE(full.stats.rebuilds, full.stats.steps)
      << what << ": the reference solver must rebuild every step";
  EXPECT_EQ(partial.hash, full.hash) << what << ": per-grain rebuilds changed the trajectory";
  EXPECT_EQ(threaded.hash, partial.hash) << what << ": per-grain rebuilds differ on 3 threads";
  EXPECT_EQ(threaded.stats.relisted_grains, partial.stats.relisted_grains) << what;
}

TEST(VerletList, PerGrainRebuildsKeepTheBitsOfRebuildingEveryStepSpheres) {
  GoldenCase c = goldenSpheres();
  c.settle_steps = 3000;
  expectSameBits(std::move(c), "spheres");
}

TEST(VerletList, PerGrainRebuildsKeepTheBitsOfRebuildingEveryStepVoronoi) {
  GoldenCase c = goldenVoronoi();
  c.settle_steps = 1200;
  expectSameBits(std::move(c), "Voronoi");
}

}  // namespace
}  // namespace runout::engine
