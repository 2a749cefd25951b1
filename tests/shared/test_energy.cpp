#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "shared/analysis/energy.h"

namespace runout::analysis {
namespace {

// A synthetic collapse: potential falls by 1 J over the run, kinetic energy rises and decays, and the loss is
// split 60/30/10 between damping, friction and rolling, with an integrator error of amplitude err_J.
struct Series {
  std::vector<double> kt, kr, pot, el, dd, df, dr;
};

Series collapse(double err_J, double dissipated0_J) {
  Series s;
  constexpr int kN = 101;
  for (int k = 0; k < kN; ++k) {
    const double t = k / (kN - 1.0);
    const double released = 1.0 - std::exp(-5.0 * t);  // of 1 J at t -> infinity, 0.9933 J at t = 1
    const double ke = 0.3 * std::sin(3.14159 * t) * std::sin(3.14159 * t);
    const double el = 0.01 * (1.0 - t);
    const double lost = released - ke - el + 0.01 + err_J * std::sin(20.0 * t);
    s.pot.push_back(2.0 - released);
    s.kt.push_back(0.8 * ke);
    s.kr.push_back(0.2 * ke);
    s.el.push_back(el);
    s.dd.push_back(dissipated0_J + 0.6 * lost);
    s.df.push_back(dissipated0_J + 0.3 * lost);
    s.dr.push_back(dissipated0_J + 0.1 * lost);
  }
  return s;
}

TEST(EnergyBudget, ExactBudgetClosesAndSplitsTheDissipation) {
  const Series s = collapse(0.0, 0.0);
  const EnergyBudget b = energyBudget(s.kt, s.kr, s.pot, s.el, s.dd, s.df, s.dr);
  ASSERT_TRUE(b.ok) << b.message;
  EXPECT_EQ(b.n, 101);
  EXPECT_NEAR(b.initial_J, 2.01, 1e-12);
  EXPECT_NEAR(b.released_J, 1.0 - std::exp(-5.0), 1e-12);
  // All released energy and the elastic energy stored at t = 0 are dissipated (KE is back to ~0 at t = 1).
  EXPECT_NEAR(b.dissipated_J, 1.0 - std::exp(-5.0) + 0.01 - 0.3 * std::pow(std::sin(3.14159), 2), 1e-12);
  EXPECT_LT(b.max_residual_J, 1e-14);
  EXPECT_LT(b.closure_rel, 1e-13);
  EXPECT_NEAR(b.damping_fraction, 0.6, 1e-12);
  EXPECT_NEAR(b.friction_fraction, 0.3, 1e-12);
  EXPECT_NEAR(b.rolling_fraction, 0.1, 1e-12);
}

TEST(EnergyBudget, ResidualIsTheLargestDriftAndCountersMayStartLate) {
  const double err = 1e-3;
  const Series s = collapse(err, 0.25);
  const EnergyBudget b = energyBudget(s.kt, s.kr, s.pot, s.el, s.dd, s.df, s.dr);
  ASSERT_TRUE(b.ok) << b.message;
  // E_total(t) - E_total(0) = err sin(20 t) at t = k/100; the largest is at k = 55 (20 t = 11, near 7 pi/2).
  EXPECT_NEAR(b.max_residual_J, err * std::abs(std::sin(11.0)), 1e-12);
  EXPECT_GT(std::abs(std::sin(11.0)), 0.9999);
  // The counters' starting value (0.25 J each) is not counted as dissipated in this record.
  EXPECT_NEAR(b.dissipated_J, 1.0 - std::exp(-5.0) + 0.01 + err * std::sin(20.0), 1e-9);
  EXPECT_NEAR(b.closure_rel, b.max_residual_J / b.dissipated_J, 1e-15);
}

TEST(EnergyBudget, RejectsBadInput) {
  const std::vector<double> two = {1.0, 1.0}, one = {1.0}, three = {1.0, 1.0, 1.0};
  EXPECT_FALSE(energyBudget(one, one, one, one, one, one, one).ok);
  const EnergyBudget b = energyBudget(two, two, two, two, two, two, three);
  EXPECT_FALSE(b.ok);
  EXPECT_FALSE(b.message.empty());
  const std::vector<double> bad = {1.0, std::nan("")};
  EXPECT_FALSE(energyBudget(two, two, two, two, bad, two, two).ok);
  // Nothing dissipated: closure_rel stays 0, the residual is still reported.
  const EnergyBudget c = energyBudget(two, two, two, two, two, two, {0.0, 0.5});
  ASSERT_TRUE(c.ok);
  EXPECT_DOUBLE_EQ(c.max_residual_J, 0.5);
  EXPECT_DOUBLE_EQ(c.dissipated_J, 0.5);
  EXPECT_DOUBLE_EQ(c.closure_rel, 1.0);
  EXPECT_DOUBLE_EQ(energyBudget(two, two, two, two, two, two, two).closure_rel, 0.0);
}

}  // namespace
}  // namespace runout::analysis
