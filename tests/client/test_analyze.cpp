// runout analyze's pure half (client/analyze.h): run points from summaries, and the across-jobs report on
// planted data with a known transition point per size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>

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

// ---- replicates --------------------------------------------------------------------------------------

const nlohmann::json kConfig = nlohmann::json::parse(R"({
  "schema": "runout.column/1", "grain_model": "sphere", "d_m": 0.002, "R_i_m": 0.01, "H_i_m": 0.02,
  "mu_p": 0.4, "mu_w": 0.4, "restitution": 0.1, "k_n_N_per_m": 100000, "preset": "standard",
  "correlation_t_s": 0.05, "seed": 7})");

TEST(Replicates, TheKeyIgnoresTheSeedButNothingElse) {
  const std::string key = replicateKeyFromConfig(kConfig);
  nlohmann::json other = kConfig;
  other["seed"] = 8;
  EXPECT_EQ(replicateKeyFromConfig(other), key);
  other.erase("seed");
  EXPECT_EQ(replicateKeyFromConfig(other), key);
  // Every other key, changed alone, makes another point.
  for (const auto& [k, v] : kConfig.items()) {
    if (k == "seed") continue;
    nlohmann::json changed = kConfig;
    changed[k] = v.is_number() ? nlohmann::json(v.get<double>() * 1.5 + 1.0) : nlohmann::json("other");
    EXPECT_NE(replicateKeyFromConfig(changed), key) << k;
    nlohmann::json dropped = kConfig;
    dropped.erase(k);
    EXPECT_NE(replicateKeyFromConfig(dropped), key) << k;
  }
  nlohmann::json extra = kConfig;
  extra["floor"] = "rough";
  EXPECT_NE(replicateKeyFromConfig(extra), key);
  // The summary fallback: the seed and the outputs (R, timing, ...) are not in it, the parameters are.
  nlohmann::json s = summary(5, 2.0, 0.4, 1.0);
  s["seed"] = 1;
  nlohmann::json t = summary(5, 2.0, 0.4, 1.3);
  t["seed"] = 2;
  t["halt_time_s"] = 0.5;
  EXPECT_EQ(replicateKeyFromSummary(s), replicateKeyFromSummary(t));
  t["mu_p"] = 0.41;
  EXPECT_NE(replicateKeyFromSummary(s), replicateKeyFromSummary(t));
  // The floor, the conventions and the polyhedral contact law change the point too.
  for (const auto& [key, a, b] :
       {std::tuple{"floor", "flat", "rough"}, std::tuple{"conventions", "runout", "mechsys"},
        std::tuple{"contact_model", "feature_sum", "patch"}}) {
    nlohmann::json u = s, v = s;
    u[key] = a;
    v[key] = b;
    EXPECT_NE(replicateKeyFromSummary(u), replicateKeyFromSummary(v)) << key;
  }
  // Poured columns: two seeds settle to different heights; the point is the height asked for.
  nlohmann::json p1 = s, p2 = s;
  p1["H_i_asked_m"] = p2["H_i_asked_m"] = 0.02;
  p1["alpha_asked"] = p2["alpha_asked"] = 2.0;
  p1["H_i_m"] = 0.0199;
  p1["alpha"] = 1.99;
  p2["H_i_m"] = 0.0197;
  p2["alpha"] = 1.97;
  EXPECT_EQ(replicateKeyFromSummary(p1), replicateKeyFromSummary(p2));
  p2["alpha_asked"] = 2.5;
  EXPECT_NE(replicateKeyFromSummary(p1), replicateKeyFromSummary(p2));
}

/// A replicate of the planted two-slope law: config with a seed, R with 5 % noise of its own.
RunPoint replicate(double L, double a_eff, double ac, double Rc, std::uint64_t seed, std::mt19937_64& rng,
                   double mu_w = 0.4) {
  std::normal_distribution<double> noise(0.0, 0.05);
  const double mu_p = 0.4;
  const double R = (a_eff <= ac ? Rc * a_eff / ac : Rc * std::sqrt(a_eff / ac)) * (1.0 + noise(rng));
  const double alpha = a_eff * std::sqrt(mu_w + 2 * mu_p);
  nlohmann::json s = summary(L, alpha, mu_p, R);
  s["mu_w"] = mu_w;
  s["seed"] = seed;
  auto p = runPointFromSummary(
      "L" + std::to_string(L) + "-a" + std::to_string(a_eff) + "-s" + std::to_string(seed), s, 2.0);
  EXPECT_TRUE(p.ok());
  nlohmann::json c = kConfig;
  c.erase("R_i_m");
  c.erase("H_i_m");
  c["R_i_over_d"] = L;
  c["alpha"] = alpha;
  c["mu_w"] = mu_w;
  c["seed"] = seed;
  p->point_key = replicateKeyFromConfig(c);
  p->point_key_source = "config";
  return *p;
}

TEST(Replicates, AnalyzeAveragesReplicatesAndBootstrapsEveryFit) {
  std::mt19937_64 rng(5);
  std::vector<RunPoint> runs;
  for (auto [L, ac, Rc] : {std::tuple{2.5, 8.0, 2.0}, std::tuple{5.0, 4.0, 2.8}}) {
    for (int k = 0; k < 10; ++k) {
      const double a = 0.5 * std::pow(24.0, k / 9.0);
      for (std::uint64_t seed = 1; seed <= 3; ++seed) runs.push_back(replicate(L, a, ac, Rc, seed, rng));
    }
  }
  // A point that differs only in mu_w is not a replicate of its neighbour, and has one run.
  runs.push_back(replicate(5.0, 1.0, 4.0, 2.8, 1, rng, 0.3));
  AnalyzeSettings settings;
  settings.n_boot = 0;
  settings.n_boot_replicates = 200;
  const AnalysisReport rep = analyzeRuns(runs, settings);
  ASSERT_EQ(rep.points.size(), 21u);
  int single = 0;
  for (const PointResult& p : rep.points) {
    if (p.mean.R.n == 1) {
      ++single;
      EXPECT_TRUE(std::isnan(p.mean.R.se));
      continue;
    }
    EXPECT_EQ(p.mean.R.n, 3);
    EXPECT_GT(p.mean.R.se, 0.0);
    EXPECT_EQ(p.key_source, "config");
    // The three runs of a point carry seeds 1, 2, 3 and the same alpha_eff.
    std::vector<std::uint64_t> seeds;
    for (int i : p.runs) seeds.push_back(*rep.runs[i].seed);
    std::sort(seeds.begin(), seeds.end());
    EXPECT_EQ(seeds, (std::vector<std::uint64_t>{1, 2, 3}));
  }
  EXPECT_EQ(single, 1);
  ASSERT_TRUE(rep.replicate_boot.ok) << rep.replicate_boot.message;
  EXPECT_EQ(rep.replicate_boot.replicated_points, 20);
  ASSERT_EQ(rep.sizes.size(), 2u);
  EXPECT_EQ(rep.sizes[0].points.size(), 10u);
  EXPECT_EQ(rep.sizes[1].points.size(), 11u);
  EXPECT_EQ(rep.sizes[1].runs.size(), 31u);
  // Pooled weights (the default) weigh the single run too; per-point 1/se^2 weights cannot, and say so.
  EXPECT_TRUE(rep.sizes[0].fit.weighted);
  EXPECT_TRUE(rep.sizes[1].fit.weighted);
  EXPECT_EQ(rep.sizes[1].weights, "n/s_pooled^2");
  AnalyzeSettings se = settings;
  se.weighting = analysis::Weighting::kStandardError;
  se.n_boot_replicates = 10;
  const AnalysisReport rse = analyzeRuns(runs, se);
  EXPECT_TRUE(rse.sizes[0].fit.weighted);
  EXPECT_EQ(rse.sizes[0].weights, "1/se^2");
  EXPECT_FALSE(rse.sizes[1].fit.weighted);
  EXPECT_NE(rse.sizes[1].weights.find("1 of 11"), std::string::npos) << rse.sizes[1].weights;
  for (const SizeResult& s : rep.sizes) {
    ASSERT_TRUE(s.fit.ok);
    EXPECT_GT(s.replicate.alpha_c.sd, 0.0);
    EXPECT_EQ(s.replicate.alpha_c.n_ok, 200);
  }
  EXPECT_NEAR(rep.sizes[0].fit.alpha_c, 8.0, 4.0 * rep.sizes[0].replicate.alpha_c.sd);
  EXPECT_NEAR(rep.sizes[1].fit.alpha_c, 4.0, 4.0 * rep.sizes[1].replicate.alpha_c.sd);
  EXPECT_NEAR(rep.sizes[1].fit.R_c, 2.8, 4.0 * rep.sizes[1].replicate.R_c.sd);
  ASSERT_TRUE(rep.collapse.ok) << rep.collapse.message;
  EXPECT_GT(rep.replicate_boot.nu.n_ok, 0);

  const nlohmann::json j = reportJson(rep);
  ASSERT_EQ(j["points"].size(), 21u);
  int with_bar = 0;
  for (const auto& p : j["points"]) {
    if (p["error_bar"].get<bool>()) {
      ++with_bar;
      EXPECT_TRUE(p["R_se"].is_number());
    } else {
      EXPECT_TRUE(p["R_se"].is_null());
    }
  }
  EXPECT_EQ(with_bar, 20);
  EXPECT_TRUE(j["sizes"][0]["replicate_bootstrap"]["alpha_c"]["std"].is_number());
  EXPECT_TRUE(j["collapse"]["replicate_bootstrap"]["nu"]["std"].is_number());
  EXPECT_EQ(j["replicate_bootstrap"]["n_boot"], 200);
  const std::string text = formatReport(rep);
  EXPECT_NE(text.find("bootstrap over replicates (200 resamples"), std::string::npos) << text;
  EXPECT_NE(text.find("1 of 21 points have one replicate: no error bar"), std::string::npos) << text;
  EXPECT_NE(text.find("(n=1)"), std::string::npos);
}

}  // namespace
}  // namespace runout::client
