// runout analyze's pure half (client/analyze.h): run points from summaries, and the across-jobs report on
// planted data with a known transition point per size.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "client/analyze.h"

namespace runout::client {
namespace {

nlohmann::json summary(double L, double alpha, double mu_p, double R, const char* status = "at_rest") {
  return {{"R_i_over_d", L},  {"alpha", alpha},     {"mu_p", mu_p},    {"mu_w", 0.4},    {"runout", R},
          {"status", status}, {"halt_time_s", 0.3}, {"H_inf_m", 0.01}, {"n_grains", 100}};
}

/// Two-slope data in log-log space: slope 1 below the break (alpha_c, R_c), 0.5 above, with 1 %
/// multiplicative noise; three frictions, so alpha_eff (not alpha) carries the law.
std::vector<RunPoint> planted(double L, double alpha_c, double R_c, std::mt19937_64& rng, int n_alpha = 10) {
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<RunPoint> runs;
  for (double mu_p : {0.2, 0.4, 0.6}) {
    for (int k = 0; k < n_alpha; ++k) {
      const double a_eff = 0.5 * std::pow(24.0, k / double(n_alpha - 1));  // 0.5 .. 12
      const double R = a_eff <= alpha_c ? R_c * a_eff / alpha_c : R_c * std::sqrt(a_eff / alpha_c);
      const double alpha = a_eff * std::sqrt(0.4 + 2 * mu_p);
      auto p = runPointFromSummary("j-" + std::to_string(runs.size()),
                                   summary(L, alpha, mu_p, R * std::exp(noise(rng))), 2.0);
      EXPECT_TRUE(p.ok());
      runs.push_back(*p);
    }
  }
  return runs;
}

TEST(Analyze, RunPointRecomputesAlphaEffWithTheGivenBeta) {
  auto p = runPointFromSummary("a", summary(5, 2.0, 0.4, 1.0), 2.0);
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p->alpha_eff, 2.0 / std::sqrt(1.2), 1e-12);
  auto q = runPointFromSummary("a", summary(5, 2.0, 0.4, 1.0), 1.0);
  ASSERT_TRUE(q.ok());
  EXPECT_NEAR(q->alpha_eff, 2.0 / std::sqrt(0.8), 1e-12);
  EXPECT_FALSE(p->xi_over_H_t.has_value());
  nlohmann::json s = summary(5, 2.0, 0.4, 1.0);
  s["diagnostics"] = {{"correlation", {{"xi_over_H_t", 0.25}}}, {"energy", {{"closure_rel", 0.01}}}};
  auto r = runPointFromSummary("a", s, 2.0);
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(*r->xi_over_H_t, 0.25);
  EXPECT_DOUBLE_EQ(*r->energy_closure, 0.01);
}

TEST(Analyze, RunPointNamesTheMissingOrMistypedKey) {
  nlohmann::json s = summary(5, 2.0, 0.4, 1.0);
  s.erase("runout");
  auto p = runPointFromSummary("a", s, 2.0);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().path, "/runout");
  s = summary(5, 2.0, 0.4, 1.0);
  s["mu_p"] = "0.4";
  p = runPointFromSummary("a", s, 2.0);
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.error().code, ErrorCode::kWrongType);
  EXPECT_EQ(p.error().path, "/mu_p");
}

TEST(Analyze, RecoversPlantedTransitionPointsPerSize) {
  std::mt19937_64 rng(7);
  std::vector<RunPoint> runs = planted(2.5, 8.0, 2.0, rng);
  for (RunPoint& p : planted(5.0, 4.0, 2.8, rng)) runs.push_back(p);
  AnalyzeSettings settings;
  settings.n_boot = 50;
  const AnalysisReport rep = analyzeRuns(runs, settings);
  ASSERT_EQ(rep.sizes.size(), 2u);
  EXPECT_DOUBLE_EQ(rep.sizes[0].R_i_over_d, 2.5);
  ASSERT_TRUE(rep.sizes[0].fit.ok);
  ASSERT_TRUE(rep.sizes[1].fit.ok);
  EXPECT_NEAR(rep.sizes[0].fit.alpha_c, 8.0, 0.4);
  EXPECT_NEAR(rep.sizes[0].fit.R_c, 2.0, 0.06);
  EXPECT_NEAR(rep.sizes[1].fit.alpha_c, 4.0, 0.2);
  EXPECT_NEAR(rep.sizes[1].fit.R_c, 2.8, 0.08);
  EXPECT_NEAR(rep.sizes[0].fit.slope_below, 1.0, 0.05);
  EXPECT_NEAR(rep.sizes[0].fit.slope_above, 0.5, 0.05);
  EXPECT_TRUE(rep.sizes[0].boot.ok);
  EXPECT_GT(rep.sizes[0].boot.alpha_c_std, 0.0);
  // Two sizes: no size law, the collapse uses the paper's alpha_c_inf.
  EXPECT_FALSE(rep.alpha_c_law.ok);
  EXPECT_EQ(rep.alpha_c_inf_source, "paper");
  EXPECT_DOUBLE_EQ(rep.alpha_c_inf, 0.2);
  const nlohmann::json j = reportJson(rep);
  EXPECT_EQ(j["sizes"].size(), 2u);
  EXPECT_EQ(j["runs"].size(), 60u);
  EXPECT_NE(formatReport(rep).find("transition point per size"), std::string::npos);
}

TEST(Analyze, UnfinishedAndZeroRunoutRunsAreSkippedWithAReason) {
  std::mt19937_64 rng(3);
  std::vector<RunPoint> runs = planted(2.5, 8.0, 2.0, rng, 6);
  runs.push_back(*runPointFromSummary("late", summary(2.5, 3.0, 0.4, 1.0, "time_limit"), 2.0));
  runs.push_back(*runPointFromSummary("flat", summary(2.5, 0.3, 0.4, 0.0), 2.0));
  const AnalysisReport rep = analyzeRuns(runs, AnalyzeSettings{});
  ASSERT_EQ(rep.skipped.size(), 2u);
  EXPECT_EQ(rep.sizes.at(0).runs.size(), 18u);
  AnalyzeSettings with;
  with.include_unfinished = true;
  EXPECT_EQ(analyzeRuns(runs, with).sizes.at(0).runs.size(), 19u);
}

TEST(Analyze, FourSizesGiveSizeLawsAndAlphaCInfFromThem) {
  // alpha_c = 0.2 + 16 L^-0.75 and R_c = 0.732 + 5.4 L^-0.3 (the paper's laws), exact break points.
  std::mt19937_64 rng(11);
  std::vector<RunPoint> runs;
  for (double L : {2.5, 5.0, 10.0, 20.0}) {
    for (RunPoint& p : planted(L, 0.2 + 16 * std::pow(L, -0.75), 0.732 + 5.4 * std::pow(L, -0.3), rng, 14)) {
      runs.push_back(p);
    }
  }
  AnalyzeSettings settings;
  settings.n_boot = 20;
  const AnalysisReport rep = analyzeRuns(runs, settings);
  ASSERT_EQ(rep.sizes.size(), 4u);
  ASSERT_TRUE(rep.alpha_c_law.ok);
  EXPECT_NEAR(rep.alpha_c_law.b, -0.75, 0.25);
  EXPECT_EQ(rep.alpha_c_inf_source, rep.alpha_c_law.c_inf > 0 ? "size law" : "paper");
}

}  // namespace
}  // namespace runout::client
