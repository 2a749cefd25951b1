// The study fits and the bootstrap over replicates (shared/analysis/study.h) on planted replicate data:
// curves with known transition points, slopes, size laws, scaling exponents and correlation exponent, each
// replicate with its own Gaussian noise. The bootstrap must recover the planted values within a few of its
// own sigmas, its sigma must match the scatter of the fit over independent noise draws, and shrink as
// 1/sqrt(replicates).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "gauss.h"
#include "shared/analysis/study.h"

namespace runout::analysis {
namespace {

// The paper's size laws (PHYSICS.md 5): alpha_c = 0.2 + 16 L^-0.75, R_c = 0.732 + 5.4 L^-0.3.
double alphaC(double L) { return 0.2 + 16.0 * std::pow(L, -0.75); }
double RC(double L) { return 0.732 + 5.4 * std::pow(L, -0.3); }

// Two slopes through (alpha_c, R_c): 1 below, 0.5 above.
double twoSlope(double a, double ac, double Rc) { return a <= ac ? Rc * a / ac : Rc * std::sqrt(a / ac); }

// n_alpha log-spaced alpha_eff spanning [alpha_c / 6, 4 alpha_c] for each size, n_rep replicates each with
// multiplicative noise of relative size `noise`.
std::vector<StudyPoint> breakStudy(const std::vector<double>& sizes, int n_alpha, int n_rep, double noise,
                                   std::uint64_t seed) {
  Gauss g(seed);
  std::vector<StudyPoint> pts;
  for (double L : sizes) {
    const double ac = alphaC(L), Rc = RC(L);
    for (int k = 0; k < n_alpha; ++k) {
      StudyPoint p;
      p.L = L;
      const double a = ac / 6.0 * std::pow(24.0, k / (n_alpha - 1.0));
      for (int r = 0; r < n_rep; ++r) {
        p.alpha_eff.push_back(a);
        p.R.push_back(twoSlope(a, ac, Rc) * (1.0 + noise * g()));
        p.xi_over_H_t.push_back(std::numeric_limits<double>::quiet_NaN());
      }
      pts.push_back(p);
    }
  }
  return pts;
}

constexpr double kNu = 1.39, kBeta1 = 0.28, kAcInf = 0.2, kZeta = 0.89;

// The collapse's planted form R = L^(-beta1/nu) F(X), X = (alpha_eff - 0.2) L^(1/nu), with the paper's two
// slopes in the master curve (as tests/shared/test_scaling.cpp), and xi / H_t = 0.5 (alpha_eff - 0.2)^-zeta.
double master(double X) { return 0.7 * X / (1.0 + std::sqrt(X / 15.0)); }

std::vector<StudyPoint> collapseStudy(int n_rep, double noise, std::uint64_t seed) {
  Gauss g(seed);
  std::vector<StudyPoint> pts;
  for (double L : {2.5, 5.0, 10.0, 20.0}) {
    for (int k = 0; k < 10; ++k) {
      StudyPoint p;
      p.L = L;
      const double a = 0.3 * std::pow(100.0, k / 9.0);
      const double X = (a - kAcInf) * std::pow(L, 1.0 / kNu);
      for (int r = 0; r < n_rep; ++r) {
        p.alpha_eff.push_back(a);
        p.R.push_back(std::pow(L, -kBeta1 / kNu) * master(X) * (1.0 + noise * g()));
        p.xi_over_H_t.push_back(0.5 * std::pow(a - kAcInf, -kZeta) * (1.0 + noise * g()));
      }
      pts.push_back(p);
    }
  }
  return pts;
}

TEST(ReplicateStats, MeanSpreadAndNoErrorForOneReplicate) {
  const ReplicateStats s = replicateStats({1.0, 2.0, 3.0, 6.0});
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(14.0 / 3.0));
  EXPECT_DOUBLE_EQ(s.se, std::sqrt(14.0 / 3.0) / 2.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 6.0);
  const ReplicateStats one = replicateStats({2.5, std::numeric_limits<double>::quiet_NaN()});
  EXPECT_EQ(one.n, 1);
  EXPECT_DOUBLE_EQ(one.mean, 2.5);
  EXPECT_TRUE(std::isnan(one.sd));
  EXPECT_TRUE(std::isnan(one.se));
  EXPECT_EQ(replicateStats({}).n, 0);
}

TEST(ReplicateStats, GroupByKeyKeepsFirstAppearanceOrder) {
  const auto g = groupByKey({"b", "a", "b", "c", "a", "b"});
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0], (std::vector<std::size_t>{0, 2, 5}));
  EXPECT_EQ(g[1], (std::vector<std::size_t>{1, 4}));
  EXPECT_EQ(g[2], (std::vector<std::size_t>{3}));
}

TEST(StudyBootstrap, RecoversPlantedBreakPointsAndSizeLawsWithinItsSigmas) {
  const std::vector<double> sizes = {2.5, 5.0, 10.0, 20.0};
  const auto pts = breakStudy(sizes, 12, 4, 0.05, 3);
  StudySettings s;
  s.n_boot_replicates = 400;
  s.n_boot_points = 0;
  const StudyFit f = fitStudy(pts, s);
  const StudyBootstrap b = bootstrapStudy(pts, f, s);
  ASSERT_TRUE(b.ok) << b.message;
  EXPECT_EQ(b.replicated_points, 48);
  ASSERT_EQ(f.sizes.size(), 4u);
  for (std::size_t z = 0; z < 4; ++z) {
    const StudySize& size = f.sizes[z];
    const SizeSpread& sp = b.sizes[z];
    ASSERT_TRUE(size.fit.ok) << size.fit.message;
    EXPECT_TRUE(size.fit.weighted);
    EXPECT_EQ(size.weights, "n/s_pooled^2");
    EXPECT_EQ(sp.alpha_c.n_ok, 400);
    const double L = sizes[z];
    // Within 4 sigma, and the sigma is a useful one (a few per cent, not a bar that admits anything).
    EXPECT_NEAR(size.fit.alpha_c, alphaC(L), 4.0 * sp.alpha_c.sd) << "L " << L;
    EXPECT_NEAR(size.fit.R_c, RC(L), 4.0 * sp.R_c.sd) << "L " << L;
    EXPECT_NEAR(size.fit.slope_below, 1.0, 4.0 * sp.slope_below.sd) << "L " << L;
    EXPECT_NEAR(size.fit.slope_above, 0.5, 4.0 * sp.slope_above.sd) << "L " << L;
    EXPECT_GT(sp.alpha_c.sd, 0.0);
    EXPECT_LT(sp.alpha_c.sd, 0.1 * alphaC(L));
    EXPECT_LT(sp.R_c.sd, 0.05 * RC(L));
    EXPECT_LT(sp.slope_below.sd, 0.1);
  }
  ASSERT_TRUE(f.alpha_c_law.ok);
  EXPECT_NEAR(f.alpha_c_law.b, -0.75, 4.0 * b.alpha_c_law_b.sd);
  EXPECT_NEAR(f.alpha_c_law.c_inf, 0.2, 4.0 * b.alpha_c_law_c_inf.sd);
  EXPECT_GT(b.alpha_c_law_b.n_ok, 300);
  EXPECT_EQ(f.alpha_c_inf_source, f.alpha_c_law.c_inf > 0 ? "size law" : "paper");
  // Reproducible: the same seed gives the same spreads.
  const StudyBootstrap again = bootstrapStudy(pts, f, s);
  EXPECT_EQ(again.sizes[1].alpha_c.sd, b.sizes[1].alpha_c.sd);
  EXPECT_EQ(again.nu.sd, b.nu.sd);
}

// Over k_studies independent noise draws of one size with n_rep replicates: the scatter (sd) of the fitted
// alpha_c, and the mean replicate-bootstrap sigma of it.
struct Calibration {
  double scatter = 0, boot_sd = 0, mean = 0, mean_se = 0;
};
Calibration calibrate(Weighting w, int n_rep, int k_studies, int n_boot, std::uint64_t seed0) {
  StudySettings s;
  s.weighting = w;
  s.n_boot_replicates = n_boot;
  s.n_boot_points = 0;
  std::vector<double> fitted;
  Calibration c;
  for (int k = 0; k < k_studies; ++k) {
    const auto pts = breakStudy({5.0}, 12, n_rep, 0.05, seed0 + k);
    const StudyFit f = fitStudy(pts, s);
    EXPECT_TRUE(f.sizes.at(0).fit.ok);
    fitted.push_back(f.sizes[0].fit.alpha_c);
    c.boot_sd += bootstrapStudy(pts, f, s).sizes.at(0).alpha_c.sd / k_studies;
  }
  const ReplicateStats st = replicateStats(fitted);
  c.scatter = st.sd;
  c.mean = st.mean;
  c.mean_se = st.se;
  return c;
}

TEST(StudyBootstrap, SigmaMatchesTheScatterOverIndependentNoiseDraws) {
  // 40 independent studies: the sd of the fitted alpha_c over them is the true error, and the mean bootstrap
  // sigma must match it. (The bootstrap of a mean of n draws underestimates its variance by (n - 1) / n, 0.87
  // in sigma for n = 4; the band allows that and the sampling error of 40 draws.) Unweighted and pooled
  // weights are calibrated; per-point 1/se^2 weights with 4 replicates are not (the bootstrap holds the
  // weights fixed while their own noise moves the fit), which is why kPooled is the default.
  double pooled_ratio = 0.0;
  for (Weighting w : {Weighting::kNone, Weighting::kPooled}) {
    const Calibration c = calibrate(w, 4, 40, 200, 100);
    if (w == Weighting::kPooled) pooled_ratio = c.boot_sd / c.scatter;
    std::printf("%s weights: scatter %.4f, bootstrap %.4f, ratio %.3f\n", weightingName(w), c.scatter,
                c.boot_sd, c.boot_sd / c.scatter);
    EXPECT_NEAR(c.mean, alphaC(5.0), 4.0 * c.mean_se) << weightingName(w);
    EXPECT_GT(c.boot_sd / c.scatter, 0.6)
        << weightingName(w) << ": bootstrap " << c.boot_sd << ", scatter " << c.scatter;
    EXPECT_LT(c.boot_sd / c.scatter, 1.3)
        << weightingName(w) << ": bootstrap " << c.boot_sd << ", scatter " << c.scatter;
  }
  // Per-point weights: the bootstrap claims well under the error it makes (0.61 against 0.98 unweighted or
  // pooled, and its scatter is 1.3 times theirs).
  const Calibration se = calibrate(Weighting::kStandardError, 4, 40, 200, 100);
  std::printf("se weights: scatter %.4f, bootstrap %.4f, ratio %.3f\n", se.scatter, se.boot_sd,
              se.boot_sd / se.scatter);
  EXPECT_LT(se.boot_sd / se.scatter, 0.8 * pooled_ratio)
      << "bootstrap " << se.boot_sd << ", scatter " << se.scatter;
}

TEST(StudyBootstrap, SigmaShrinksAsOneOverSqrtReplicates) {
  // Four times the replicates: half the sigma, times sqrt(3/4) / sqrt(15/16) = 0.89 from the bootstrap's
  // (n - 1) / n: 1.79. Averaged over 12 noise draws each, as one draw's sigma scatters by tens of per cent.
  const Calibration few = calibrate(Weighting::kPooled, 4, 12, 100, 300);
  const Calibration many = calibrate(Weighting::kPooled, 16, 12, 100, 400);
  EXPECT_GT(few.boot_sd / many.boot_sd, 1.45) << few.boot_sd << " vs " << many.boot_sd;
  EXPECT_LT(few.boot_sd / many.boot_sd, 2.2) << few.boot_sd << " vs " << many.boot_sd;
}

TEST(StudyBootstrap, RecoversPlantedNuBeta1AndZetaAndShrinksWithReplicates) {
  StudySettings s;
  s.alpha_c_inf = kAcInf;
  s.n_boot_replicates = 100;
  s.n_boot_points = 0;
  const auto few = collapseStudy(3, 0.04, 5);
  const StudyFit f = fitStudy(few, s);
  const StudyBootstrap b = bootstrapStudy(few, f, s);
  ASSERT_TRUE(b.ok) << b.message;
  EXPECT_EQ(f.alpha_c_inf_source, "setting");
  ASSERT_TRUE(f.collapse.ok) << f.collapse.message;
  ASSERT_TRUE(f.xi_law.ok);
  EXPECT_TRUE(f.xi_law.weighted);
  EXPECT_GT(b.nu.n_ok, 95);
  EXPECT_NEAR(f.collapse.nu, kNu, 4.0 * b.nu.sd);
  EXPECT_NEAR(f.collapse.beta1, kBeta1, 4.0 * b.beta1.sd);
  EXPECT_NEAR(-f.xi_law.p, kZeta, 4.0 * b.zeta.sd);
  EXPECT_LT(b.nu.sd, 0.1 * kNu);
  EXPECT_LT(b.beta1.sd, 0.2 * kBeta1);
  EXPECT_LT(b.zeta.sd, 0.05);
  // 12 replicates instead of 3: sigma / 2 (times 0.88 from (n - 1) / n), for three noise draws each.
  double sd3[3] = {0, 0, 0}, sd12[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const auto a = collapseStudy(3, 0.04, 50 + k), c = collapseStudy(12, 0.04, 60 + k);
    const StudyBootstrap ba = bootstrapStudy(a, fitStudy(a, s), s), bc = bootstrapStudy(c, fitStudy(c, s), s);
    sd3[0] += ba.nu.sd, sd3[1] += ba.beta1.sd, sd3[2] += ba.zeta.sd;
    sd12[0] += bc.nu.sd, sd12[1] += bc.beta1.sd, sd12[2] += bc.zeta.sd;
  }
  for (int q = 0; q < 3; ++q) {
    EXPECT_GT(sd3[q] / sd12[q], 1.4) << "quantity " << q;
    EXPECT_LT(sd3[q] / sd12[q], 2.4) << "quantity " << q;
  }
}

TEST(StudyBootstrap, SingleReplicatesGiveNoReplicateErrorAndUnweightedFits) {
  const auto pts = breakStudy({5.0}, 10, 1, 0.02, 9);
  StudySettings s;
  s.n_boot_points = 50;
  const StudyFit f = fitStudy(pts, s);
  ASSERT_TRUE(f.sizes.at(0).fit.ok);
  EXPECT_FALSE(f.sizes[0].fit.weighted);
  EXPECT_NE(f.sizes[0].weights.find("nothing to pool"), std::string::npos) << f.sizes[0].weights;
  EXPECT_TRUE(f.sizes[0].boot.ok);  // the point-resampling bootstrap still runs
  const StudyBootstrap b = bootstrapStudy(pts, f, s);
  EXPECT_FALSE(b.ok);
  EXPECT_EQ(b.replicated_points, 0);
  EXPECT_NE(b.message.find("no point has more than one replicate"), std::string::npos);
  // With per-point weights, one point without an error makes the size's fit unweighted, and says so; pooled
  // weights give the single run the pooled variance (weight 1 / s^2, a third of its neighbours').
  auto mixed = breakStudy({5.0}, 10, 3, 0.02, 10);
  mixed[4].alpha_eff.resize(1);
  mixed[4].R.resize(1);
  mixed[4].xi_over_H_t.resize(1);
  StudySettings se = s;
  se.weighting = Weighting::kStandardError;
  const StudyFit g = fitStudy(mixed, se);
  EXPECT_FALSE(g.sizes.at(0).fit.weighted);
  EXPECT_NE(g.sizes[0].weights.find("1 of 10"), std::string::npos);
  EXPECT_TRUE(bootstrapStudy(mixed, g, se).ok);
  const StudyFit h = fitStudy(mixed, s);
  EXPECT_TRUE(h.sizes.at(0).fit.weighted);
  EXPECT_DOUBLE_EQ(h.w_R[4] * 3.0, h.w_R[3]);
}

}  // namespace
}  // namespace runout::analysis
