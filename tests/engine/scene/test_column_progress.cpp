// The phases of a column run's progress (engine/scene/column.h, PROTOCOL.md 5.12): building, then the
// settle's exact step fraction, then the collapse's estimate ending at 1. Reports are asked for at every
// check (interval 0), so what is seen does not depend on the machine's speed.
#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "engine/scene/column.h"

namespace runout::engine {
namespace {

TEST(ColumnProgress, PhasesInOrderWithTheirOwnFractions) {
  ColumnDef def;
  def.model = GrainShape::kSphere;
  def.d_m = 0.002;
  def.R_i_m = 2.5 * def.d_m;
  def.H_i_m = 2.0 * def.R_i_m;
  def.settle_s = 0.005;
  def.t_max_s = 1.0;
  def.seed = 3;
  std::vector<ColumnProgress> seen;
  const ColumnRun run = runColumn(
      def,
      [&](const ColumnProgress& p) {
        seen.push_back(p);
        return true;
      },
      0.0);
  ASSERT_EQ(run.status, RunStatus::kAtRest) << run.message;
  ASSERT_GT(seen.size(), 10u);
  EXPECT_EQ(seen.front().phase, RunPhase::kBuilding);
  EXPECT_FALSE(seen.front().phase_fraction);
  EXPECT_STREQ(runPhaseName(seen.front().phase), "building");

  int last_phase = 0;
  double last_settle = -1.0;
  std::set<double> settle_fractions;
  std::set<std::string> estimates;
  for (const ColumnProgress& p : seen) {
    const int phase = static_cast<int>(p.phase);
    EXPECT_GE(phase, last_phase) << "phases go forward only";
    last_phase = phase;
    EXPECT_GE(p.fraction, 0.0);
    EXPECT_LE(p.fraction, 1.0);
    if (p.phase == RunPhase::kSettling) {
      ASSERT_TRUE(p.phase_fraction);
      EXPECT_GE(*p.phase_fraction, last_settle) << "the step count never goes back";
      last_settle = *p.phase_fraction;
      settle_fractions.insert(*p.phase_fraction);
      EXPECT_STREQ(p.estimate, "steps");
      EXPECT_EQ(p.time_s, 0.0);  // time_s counts from the release
    }
    if (p.phase == RunPhase::kCollapsing) {
      ASSERT_TRUE(p.phase_fraction);
      EXPECT_GE(*p.phase_fraction, 0.0);
      EXPECT_LE(*p.phase_fraction, 1.0);
      EXPECT_EQ(p.phase_time_s, p.time_s);
      estimates.insert(p.estimate);
    }
  }
  EXPECT_GT(settle_fractions.size(), 2u);
  EXPECT_EQ(*settle_fractions.rbegin(), 1.0) << "interval 0 reports the settle's last step";
  // The collapse starts on the free-fall estimate and moves to the kinetic-energy decay once KE peaked.
  EXPECT_TRUE(estimates.count("free_fall")) << "estimates seen: " << estimates.size();
  EXPECT_TRUE(estimates.count("ke_decay"));
  const ColumnProgress& end = seen.back();
  EXPECT_EQ(end.phase, RunPhase::kCollapsing);
  EXPECT_EQ(*end.phase_fraction, 1.0);
  EXPECT_EQ(end.fraction, 1.0);
  EXPECT_EQ(end.phase_eta_s, 0.0);
  EXPECT_NEAR(end.time_s, run.end_time_s, 1e-12);
}

}  // namespace
}  // namespace runout::engine
