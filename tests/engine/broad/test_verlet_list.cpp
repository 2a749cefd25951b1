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
#include "broad/verlet_list.h"
#include "engine/world/world_builder.h"
#include "narrow/feature_key.h"
#include "narrow/feature_pair.h"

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

// The d0 skip must hold for near-parallel edges. Two sphero-cubes face to face, B turned about z by
// 0.9e-5 rad (below the parallel threshold of closestSegmentSegment, which then takes the middle of the
// edges' overlap); B then turns on to 1.2e-5 rad (past it: the exact closest pair, at an edge end, ~1e-8 m
// nearer). Every listed feature pair must still be at least d0 minus the motion bound apart, or the contact
// loop skips it while it touches: the lists stored the middle-of-overlap distance as d0 and lost such
// springs (0.5-7 nm overlaps) in test_extremes' cubic lattice, on main and with per-grain rebuilds alike.
TEST(VerletList, TheD0SkipHoldsForNearParallelEdges) {
  constexpr double kD = 0.002, kRho = 2650.0;
  const double half = 0.5 * kD / 1.1, rs = 0.1 * half, skin = 0.05 * kD;
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 h = Vec3::Constant(half);
  const double gap = 3e-9;  // cores 2 r_s + 3 nm apart at the middle of the faces
  const Vec3 xb(2.0 * half + 2.0 * rs + gap, 0.0, 0.0);
  addBoxGrain(w, h, rs, kRho, Vec3::Zero(), Quat::Identity());
  addBoxGrain(w, h, rs, kRho, xb, Quat(Eigen::AngleAxisd(0.9e-5, Vec3::UnitZ())));
  updateWorldGeometry(w);
  VerletList list;
  list.init(w);
  list.rebuild(w, skin, 1);
  ASSERT_EQ(list.pairs().size(), 1u);
  w.q[1] = Quat(Eigen::AngleAxisd(1.2e-5, Vec3::UnitZ()));
  updateWorldGeometry(w);
  ASSERT_FALSE(list.needsRebuild(w, skin, 1)) << "the lists must stay, or nothing is tested";
  const double r_sum = 2.0 * rs;
  const double motion =
      (list.dx()[0] - list.dx()[1] - list.pairDx0()[0]).norm() + list.rot()[0] + list.rot()[1];
  int edge_pairs = 0, touching = 0;
  for (const ListedFeature& f : list.features()) {
    Vec3 ca, cb;
    if (!featureClosestPoints(w.shapes, w.vert_world.data(), w.normal_world.data(), featureKeyType(f.key),
                              f.fa, f.fb, r_sum + 1e-6, ca, cb))
      continue;
    const double d = (cb - ca).norm();
    edge_pairs += featureKeyType(f.key) == kEdgeEdge;
    touching += d < r_sum;
    EXPECT_GE(d, f.d0 - motion) << "feature type " << int(featureKeyType(f.key)) << " key " << f.key << ": "
                                << (f.d0 - motion - d) << " m nearer than the d0 bound";
  }
  EXPECT_GT(edge_pairs, 0);
  EXPECT_GT(touching, 0) << "the turned face must touch at its near edge";
}

// A pair re-listed beside a grain that keeps its old reference (rebuildMoved) carries that grain's motion
// so far as its dx0 (VerletList::pairDx0): afterwards only the relative motion since the listing widens its
// d0 skip. Cubes A and B face to face (and six far apart, so the rebuild is partial): A moves past half the
// skin and is re-listed, B moved a little (below the re-listing threshold) and is kept. Then both move on
// together: the skip window must stay at the rotation bound (the old d0 - margin rule widened it by twice
// B's motion), and every listed feature pair must still be at least d0 minus the window apart, before and
// after B then moves towards A.
TEST(VerletList, ARelistedPairCountsOnlyTheMotionSinceItWasListed) {
  constexpr double kD = 0.002, kRho = 2650.0;
  const double half = 0.5 * kD / 1.1, rs = 0.1 * half, skin = 0.1 * kD;
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 h = Vec3::Constant(half);
  const double gap = 0.2 * skin;  // cores 2 r_s + gap apart
  addBoxGrain(w, h, rs, kRho, Vec3::Zero(), Quat::Identity());
  addBoxGrain(w, h, rs, kRho, Vec3(2.0 * half + 2.0 * rs + gap, 0.0, 0.0), Quat::Identity());
  for (int i = 0; i < 6; ++i)
    addBoxGrain(w, h, rs, kRho, Vec3(0.0, 10.0 * kD * (i + 1), 0.0), Quat::Identity());
  updateWorldGeometry(w);
  VerletList list;
  list.init(w);
  list.rebuild(w, skin, 1);
  ASSERT_EQ(list.pairs().size(), 1u);
  auto window = [&](std::size_t k) {
    const ListedPair& p = list.pairs()[k];
    return (list.dx()[p.a] - list.dx()[p.b] - list.pairDx0()[k]).norm() + list.rot()[p.a] + list.rot()[p.b];
  };
  auto expectSound = [&](const char* when) {
    int listed = 0;
    for (std::size_t k = 0; k < list.pairs().size(); ++k) {
      const ListedPair& p = list.pairs()[k];
      for (int f = p.begin; f < p.end; ++f) {
        const ListedFeature& lf = list.features()[f];
        Vec3 ca, cb;
        ++listed;
        if (!featureClosestPoints(w.shapes, w.vert_world.data(), w.normal_world.data(),
                                  featureKeyType(lf.key), lf.fa, lf.fb, 1.0, ca, cb))
          continue;
        EXPECT_GE((cb - ca).norm(), lf.d0 - window(k)) << when << ": feature key " << lf.key;
      }
    }
    EXPECT_GT(listed, 0) << when;
  };
  // B creeps 0.05 skin along +y (below the sixteenth), A jumps 0.6 skin along +y: A alone is re-listed.
  const Vec3 creep(0.0, 0.05 * skin, 0.0);
  w.x[1] += creep;
  w.x[0] += Vec3(0.0, 0.6 * skin, 0.0);
  updateWorldGeometry(w);
  ASSERT_TRUE(list.needsRebuild(w, skin, 1));
  ASSERT_EQ(list.rebuildMoved(w, skin, 1), 1) << "A alone must be re-listed, or nothing is tested";
  ASSERT_EQ(list.pairs().size(), 1u);
  EXPECT_EQ(list.pairDx0()[0], (-creep).eval());
  // Both move on together by 0.3 skin: no relative motion since the listing.
  const Vec3 together(0.0, 0.0, 0.3 * skin);
  w.x[0] += together;
  w.x[1] += together;
  updateWorldGeometry(w);
  ASSERT_FALSE(list.needsRebuild(w, skin, 1));
  EXPECT_LT(window(0), 1e-12 * kD) << "co-moving grains must not widen the skip window";
  expectSound("co-moving");
  // B moves towards A by half the gap: the window is that motion, and the bound still holds.
  w.x[1] -= Vec3(0.5 * gap, 0.0, 0.0);
  updateWorldGeometry(w);
  ASSERT_FALSE(list.needsRebuild(w, skin, 1));
  EXPECT_NEAR(window(0), 0.5 * gap, 1e-12 * kD);
  expectSound("approaching");
}

}  // namespace
}  // namespace runout::engine
