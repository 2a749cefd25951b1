// Same answer on any thread count: the golden scenes and a short column run (runScene, the stop rule and
// its summary) on 1, 2, 3 and 8 threads must give bitwise the same final state, the same summary and the
// stored golden hashes. The thread split is deterministic by construction (docs/engine.md "Threads"):
// this test is what keeps it so. On a machine with fewer cores the extra threads time-share, which
// changes nothing but the wall time.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>

#include "engine/scene/column.h"
#include "golden.h"
#include "golden_hashes.h"

namespace runout::engine {
namespace {

constexpr int kThreadCounts[] = {1, 2, 3, 8};

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void goldenOnThreads(GoldenCase (*make)(), std::uint64_t expected, const char* what) {
  for (int threads : kThreadCounts) {
    GoldenCase c = make();
    c.scene.params.threads = threads;
    const GoldenRun r = runGolden(c);
    std::printf("[measured] %s, %d threads: hash 0x%016llx\n", what, threads,
                static_cast<unsigned long long>(r.hash));
    ASSERT_TRUE(r.ok) << what << ", " << threads << " threads: " << r.message;
    EXPECT_EQ(r.hash, expected) << what << ", " << threads << " threads";
  }
}

TEST(Threads, VoronoiGoldenOnAnyThreadCount) {
  goldenOnThreads(goldenVoronoi, kVoronoiHash, "Voronoi golden column");
}

TEST(Threads, VoronoiPatchGoldenOnAnyThreadCount) {
  goldenOnThreads(goldenVoronoiPatch, kVoronoiPatchHash, "Voronoi golden column, contact_model patch");
}

TEST(Threads, SpheresGoldenOnAnyThreadCount) {
  goldenOnThreads(goldenSpheres, kSphereHash, "sphere golden column");
}

// A whole (short) column run: release, the stop rule, the summary a job reports, the energy account.
void runOnThreads(GrainShape model, const char* what) {
  ColumnDef def;
  def.model = model;
  def.d_m = 0.002;
  def.R_i_m = 3.0 * def.d_m;
  def.H_i_m = 2.0 * def.R_i_m;
  def.sphero_radius_m = 0.05 * def.d_m;
  def.t_max_s = model == GrainShape::kSphere ? 0.03 : 0.01;
  def.seed = 5;
  RecordDef rec;
  rec.series_interval_s = 0.002;
  rec.contact_snapshot_s = 0.004;
  ColumnRun base;
  for (int threads : kThreadCounts) {
    ColumnScene scene = buildColumn(def);
    scene.params.threads = threads;
    ColumnRun run = runScene(std::move(scene), def, {}, 1.0, rec);
    const std::uint64_t h = stateHash(run.scene.world);
    std::printf("[measured] %s, %d threads: %d grains, %lld steps, status %s, KE %.17g J, hash 0x%016llx\n",
                what, threads, run.scene.world.size(), static_cast<long long>(run.steps),
                runStatusName(run.status), run.final_kinetic_J, static_cast<unsigned long long>(h));
    ASSERT_NE(run.status, RunStatus::kFailed) << what << ": " << run.message;
    if (threads == 1) {
      base = std::move(run);
      continue;
    }
    EXPECT_EQ(h, stateHash(base.scene.world)) << what << ", " << threads << " threads: final state";
    EXPECT_EQ(run.status, base.status) << what << ", " << threads << " threads";
    EXPECT_EQ(run.steps, base.steps) << what << ", " << threads << " threads";
    EXPECT_TRUE(sameBits(run.final_kinetic_J, base.final_kinetic_J)) << what << ", " << threads << " threads";
    EXPECT_TRUE(sameBits(run.halt_time_s, base.halt_time_s)) << what << ", " << threads << " threads";
    EXPECT_TRUE(sameBits(run.released_potential_J, base.released_potential_J)) << what;
    EXPECT_EQ(run.stats.rebuilds, base.stats.rebuilds) << what;
    EXPECT_EQ(run.stats.active_contacts, base.stats.active_contacts) << what;
    EXPECT_EQ(run.stats.feature_evals, base.stats.feature_evals) << what;
    // The series (energy budget, front, contact count) and the contact snapshot: the same bits.
    ASSERT_EQ(run.record.series.size(), base.record.series.size()) << what;
    for (std::size_t k = 0; k < run.record.series.size(); ++k)
      EXPECT_EQ(std::memcmp(&run.record.series[k], &base.record.series[k], sizeof run.record.series[k]), 0)
          << what << ", " << threads << " threads: series sample " << k;
    ASSERT_TRUE(run.record.contacts.has_value() && base.record.contacts.has_value()) << what;
    const auto& ca = run.record.contacts->contacts;
    const auto& cb = base.record.contacts->contacts;
    ASSERT_EQ(ca.size(), cb.size()) << what;
    ASSERT_GT(ca.size(), 0u) << what;
    for (std::size_t k = 0; k < ca.size(); ++k)
      EXPECT_EQ(std::memcmp(&ca[k], &cb[k], sizeof ca[k]), 0)
          << what << ", " << threads << " threads: contact " << k;
  }
}

TEST(Threads, SphereColumnRunOnAnyThreadCount) { runOnThreads(GrainShape::kSphere, "sphere column"); }

TEST(Threads, VoronoiColumnRunOnAnyThreadCount) {
  runOnThreads(GrainShape::kSpheroPolyhedron, "Voronoi column");
}

}  // namespace
}  // namespace runout::engine
