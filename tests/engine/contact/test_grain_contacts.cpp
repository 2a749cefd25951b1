// The feature_sum contact loop's clear bounds (engine/src/contact/contact_store.h, ContactStore::pair_path):
// a feature pair evaluated apart is skipped until the pair's accumulated motion bound reaches its clear
// bound. Sound only if every feature pair so skipped is still apart: checked here by brute force after each
// contact loop, on cubes that jitter face to face a few nanometres apart (translations and rotations of the
// order of that gap each step, so features come into contact and leave again), one of them tilted across
// the near-parallel threshold of closestSegmentSegment (its middle-of-overlap pair is farther than the
// edges are: the bound must be segmentDistanceLowerBound's, docs/engine.md 3).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "broad/verlet_list.h"
#include "contact/contact_store.h"
#include "contact/grain_contacts.h"
#include "engine/world/world_builder.h"
#include "narrow/feature_pair.h"

namespace runout::engine {
namespace {

TEST(GrainContacts, FeaturesSkippedByTheirClearBoundAreApart) {
  constexpr double kD = 0.002, kRho = 2650.0;
  const double half = 0.5 * kD / 1.1, rs = 0.1 * half, skin = 0.05 * kD;
  const double gap = 3e-9;  // cores 2 r_s + 3 nm apart where the faces meet
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 h = Vec3::Constant(half);
  const double pitch = 2.0 * half + 2.0 * rs + gap;
  // A row of four along x (the second tilted 0.9e-5 rad about z, below the parallel threshold) and one on
  // top of the first.
  addBoxGrain(w, h, rs, kRho, Vec3::Zero(), Quat::Identity());
  addBoxGrain(w, h, rs, kRho, Vec3(pitch, 0.0, 0.0), Quat(Eigen::AngleAxisd(0.9e-5, Vec3::UnitZ())));
  addBoxGrain(w, h, rs, kRho, Vec3(2.0 * pitch, 0.0, 0.0), Quat::Identity());
  addBoxGrain(w, h, rs, kRho, Vec3(3.0 * pitch, 0.0, 0.0), Quat::Identity());
  addBoxGrain(w, h, rs, kRho, Vec3(0.0, 0.0, pitch), Quat::Identity());
  updateWorldGeometry(w);
  for (int i = 0; i < w.size(); ++i) {
    w.force[i].setZero();
    w.torque[i].setZero();
  }
  VerletList list;
  list.init(w);
  list.rebuild(w, skin, 1);
  ContactStore store;
  auto g_n_of = [](double) { return 0.0; };
  store.adopt(w, list, g_n_of, 1);
  ASSERT_GE(store.pairs.size(), 4u);
  GrainContacts contacts;
  ContactMaterial m;
  ContactContext ctx;
  ctx.dt = 1e-6;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::int64_t skipped = 0, parallel_skipped = 0, touching = 0, evals = 0;
  for (int step = 0; step < 400; ++step) {
    // Each grain translates by up to 1.5 nm per axis and turns by up to 2e-6 rad (a chord of ~1.6 nm at
    // the corners), pulled back towards its start so the row stays a few nanometres apart.
    for (int i = 1; i < w.size(); ++i) {
      const Vec3 start = i == 4 ? Vec3(0.0, 0.0, pitch) : Vec3(i * pitch, 0.0, 0.0);
      w.x[i] += 1.5e-9 * Vec3(u(rng), u(rng), u(rng)) - 0.05 * (w.x[i] - start);
      const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
      w.q[i] = (Quat(Eigen::AngleAxisd(2e-6 * u(rng), axis)) * w.q[i]).normalized();
    }
    updateWorldGeometry(w);
    if (list.needsRebuild(w, skin, 1)) {
      list.rebuildMoved(w, skin, 1);
      store.adopt(w, list, g_n_of, 1);
    }
    FailureNote note;
    const PairCounts c = contacts.evaluate(w, store, list, m, ctx, nullptr, note);
    ASSERT_FALSE(note.any()) << note.message;
    evals += c.evals;
    touching += c.active;
    // Every feature pair whose bound is above its pair's path now was either found apart now or skipped:
    // the exact evaluation must find it apart (or rejected by a bound), with no flag set.
    for (std::size_t k = 0; k < store.pairs.size(); ++k) {
      const GrainPair& p = store.pairs[k];
      const double r_sum = w.radius[p.a] + w.radius[p.b];
      for (int f = p.begin; f < p.end; ++f) {
        if (!(static_cast<double>(store.feat_clear[f]) > store.pair_path[k])) continue;
        ++skipped;
        EXPECT_EQ(store.feat_touch[f], 0) << "step " << step << " feature " << f;
        Vec3 ca, cb;
        double lower;
        bool parallel = false;
        if (!featureClosestPoints(w.shapes, w.vert_world.data(), w.normal_world.data(), store.feat_type[f],
                                  store.feat_ref[f][0], store.feat_ref[f][1], r_sum, ca, cb, lower, parallel))
          continue;
        parallel_skipped += parallel;
        EXPECT_GE((cb - ca).squaredNorm(), r_sum * r_sum)
            << "step " << step << " pair " << k << " feature " << f << ": skipped by its clear bound at "
            << (r_sum - (cb - ca).norm()) << " m overlap";
      }
    }
  }
  std::printf(
      "[ clear    ] %lld feature-pair checks above their bound (%lld near-parallel edges), %lld "
      "evaluations, %lld touching over 400 loops\n",
      static_cast<long long>(skipped), static_cast<long long>(parallel_skipped),
      static_cast<long long>(evals), static_cast<long long>(touching));
  EXPECT_GT(skipped, 0) << "nothing was skipped: nothing tested";
  EXPECT_GT(parallel_skipped, 0) << "no near-parallel edge pair was skipped: that case is not tested";
  EXPECT_GT(touching, 0) << "nothing touched: the gaps are too wide to test anything";
}

}  // namespace
}  // namespace runout::engine
