#include "shared/analysis/scaling.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

namespace runout::analysis {
namespace {

constexpr int kMaxDegree = 7;                // cap on the master curve's degree (fixed-capacity matrices)
constexpr double kAMin = 0.02, kAMax = 2.5;  // grid over a = 1/nu
constexpr double kBMin = -2.0, kBMax = 2.0;  // grid over b = beta1/nu
constexpr int kGridA = 50, kGridB = 40;

// The runs the fit uses, in logarithms.
struct Points {
  std::vector<double> lnL, lnDa, lnR;
  int degree = 3;
  std::size_t size() const { return lnL.size(); }
};

int countSizes(const std::vector<double>& lnL) {
  std::vector<double> s = lnL;
  std::sort(s.begin(), s.end());
  return static_cast<int>(std::unique(s.begin(), s.end()) - s.begin());
}

// Residuals v_i - P(u_i) of the least-squares master curve for (a, b); false when the fit is singular.
bool masterResiduals(const Points& p, double a, double b, Eigen::VectorXd& r) {
  const int n = static_cast<int>(p.size());
  double umin = std::numeric_limits<double>::infinity(), umax = -umin;
  for (int i = 0; i < n; ++i) {
    const double u = p.lnDa[i] + a * p.lnL[i];
    umin = std::min(umin, u);
    umax = std::max(umax, u);
  }
  // P in the scaled variable s = (u - mid) / half in [-1, 1]: the residuals do not depend on this affine
  // change, and it keeps the 4x4 normal equations well conditioned. Normal equations rather than a QR of the
  // n x 4 design matrix: the grid evaluates this a few thousand times per fit and per bootstrap resample.
  const double mid = 0.5 * (umin + umax), half = 0.5 * (umax - umin);
  if (!(half > 1e-12)) return false;
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDegree + 1, kMaxDegree + 1>;
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDegree + 1, 1>;
  const int m = p.degree + 1;
  Mat G = Mat::Zero(m, m);
  Vec h = Vec::Zero(m), phi(m);
  auto basis = [&](int i) {
    const double s = (p.lnDa[i] + a * p.lnL[i] - mid) / half;
    phi(0) = 1.0;
    for (int k = 1; k < m; ++k) phi(k) = phi(k - 1) * s;
  };
  for (int i = 0; i < n; ++i) {
    basis(i);
    G.noalias() += phi * phi.transpose();
    h += phi * (p.lnR[i] + b * p.lnL[i]);
  }
  const Eigen::LDLT<Mat> ldlt(G);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return false;
  const Vec c = ldlt.solve(h);
  r.resize(n);
  for (int i = 0; i < n; ++i) {
    basis(i);
    r(i) = p.lnR[i] + b * p.lnL[i] - phi.dot(c);
  }
  return r.allFinite();
}

double cost(const Points& p, double a, double b) {
  Eigen::VectorXd r;
  if (!masterResiduals(p, a, b, r)) return std::numeric_limits<double>::infinity();
  return r.squaredNorm() / static_cast<double>(p.size());
}

// Share of points whose u lies within the u range of at least one other size.
double overlapShare(const Points& p, double a) {
  struct Range {
    double lnL, lo, hi;
  };
  std::vector<Range> ranges;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double u = p.lnDa[i] + a * p.lnL[i];
    auto it = std::find_if(ranges.begin(), ranges.end(), [&](const Range& g) { return g.lnL == p.lnL[i]; });
    if (it == ranges.end())
      ranges.push_back({p.lnL[i], u, u});
    else {
      it->lo = std::min(it->lo, u);
      it->hi = std::max(it->hi, u);
    }
  }
  std::size_t inside = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double u = p.lnDa[i] + a * p.lnL[i];
    for (const Range& g : ranges) {
      if (g.lnL != p.lnL[i] && u >= g.lo && u <= g.hi) {
        ++inside;
        break;
      }
    }
  }
  return n > 0 ? static_cast<double>(inside) / static_cast<double>(n) : 0.0;
}

// Residual vector (scaled so that its squared norm is the cost) for Eigen's LevenbergMarquardt.
struct CollapseFunctor {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const Points* p;

  int inputs() const { return 2; }
  int values() const { return static_cast<int>(p->size()); }

  int operator()(const Eigen::VectorXd& q, Eigen::VectorXd& f) const {
    Eigen::VectorXd r;
    // A singular master-curve fit (all u equal) gets a large flat residual: LM rejects the step. Returning an
    // error code instead would leave f unsized inside NumericalDiff, which does not check it.
    if (!masterResiduals(*p, q(0), q(1), r)) r = Eigen::VectorXd::Constant(values(), 1e3);
    f = r / std::sqrt(static_cast<double>(p->size()));
    return 0;
  }
};

struct Optimum {
  double a = 0, b = 0, cost = std::numeric_limits<double>::infinity();
};

Optimum minimise(const Points& p) {
  Optimum best;
  for (int ia = 0; ia <= kGridA; ++ia) {
    const double a = kAMin + (kAMax - kAMin) * ia / kGridA;
    for (int ib = 0; ib <= kGridB; ++ib) {
      const double b = kBMin + (kBMax - kBMin) * ib / kGridB;
      const double c = cost(p, a, b);
      if (c < best.cost) best = {a, b, c};
    }
  }
  if (!std::isfinite(best.cost)) return best;
  CollapseFunctor f{&p};
  Eigen::NumericalDiff<CollapseFunctor> nd(f);
  Eigen::LevenbergMarquardt<Eigen::NumericalDiff<CollapseFunctor>> lm(nd);
  Eigen::VectorXd q(2);
  q << best.a, best.b;
  lm.minimize(q);
  if (q.allFinite() && q(0) > 0.0) {
    const double c = cost(p, q(0), q(1));
    if (c <= best.cost) best = {q(0), q(1), c};
  }
  return best;
}

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

void sampleStd(const std::vector<double>& s, double& sd) {
  double m = 0.0;
  for (double x : s) m += x;
  m /= static_cast<double>(s.size());
  double q = 0.0;
  for (double x : s) q += (x - m) * (x - m);
  sd = std::sqrt(q / static_cast<double>(s.size() - 1));
}

}  // namespace

ScalingCollapseFit fitScalingCollapse(const std::vector<double>& L, const std::vector<double>& alpha_eff,
                                      const std::vector<double>& R, double alpha_c_inf, int n_boot,
                                      std::uint64_t seed, const ScalingCollapseSettings& settings) {
  ScalingCollapseFit fit;
  fit.alpha_c_inf = alpha_c_inf;
  if (L.size() != alpha_eff.size() || R.size() != alpha_eff.size()) {
    fit.message = "L, alpha_eff and R differ in size";
    return fit;
  }
  if (!std::isfinite(alpha_c_inf)) {
    fit.message = "alpha_c_inf is not finite";
    return fit;
  }
  if (settings.degree < 1 || settings.degree > kMaxDegree) {
    fit.message = "master-curve degree must be 1 to 7";
    return fit;
  }
  Points p;
  p.degree = settings.degree;
  for (std::size_t i = 0; i < L.size(); ++i) {
    const double da = alpha_eff[i] - alpha_c_inf;
    if (L[i] > 0.0 && da > 0.0 && R[i] > 0.0 && std::isfinite(L[i]) && std::isfinite(da) &&
        std::isfinite(R[i])) {
      p.lnL.push_back(std::log(L[i]));
      p.lnDa.push_back(std::log(da));
      p.lnR.push_back(std::log(R[i]));
    }
  }
  fit.n = static_cast<int>(p.size());
  fit.n_sizes = countSizes(p.lnL);
  // P's coefficients, (a, b), and at least one residual degree of freedom.
  if (fit.n < settings.degree + 4 || fit.n_sizes < 2) {
    fit.message =
        "needs at least degree + 4 points with alpha_eff > alpha_c_inf and R > 0, on at least 2 sizes";
    return fit;
  }
  const Optimum o = minimise(p);
  if (!std::isfinite(o.cost)) {
    fit.message = "degenerate data: the master-curve least squares failed everywhere";
    return fit;
  }
  fit.nu = 1.0 / o.a;
  fit.beta1 = o.b / o.a;
  fit.cost = o.cost;
  fit.overlap = overlapShare(p, o.a);
  if (!(fit.overlap > 0.0)) {
    fit.message = "the sizes do not overlap in X at the optimum: the collapse is not determined";
    return fit;
  }
  fit.ok = true;

  if (n_boot <= 0) return fit;
  std::mt19937_64 rng(seed);
  const std::size_t n = p.size();
  Points s;
  s.degree = p.degree;
  s.lnL.resize(n);
  s.lnDa.resize(n);
  s.lnR.resize(n);
  std::vector<double> nus, betas;
  for (int k = 0; k < n_boot; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j =
          std::min(n - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n)));
      s.lnL[i] = p.lnL[j];
      s.lnDa[i] = p.lnDa[j];
      s.lnR[i] = p.lnR[j];
    }
    if (countSizes(s.lnL) < 2) continue;
    const Optimum b = minimise(s);
    if (!std::isfinite(b.cost) || !(overlapShare(s, b.a) > 0.0)) continue;
    nus.push_back(1.0 / b.a);
    betas.push_back(b.b / b.a);
  }
  fit.n_boot_ok = static_cast<int>(nus.size());
  if (fit.n_boot_ok >= 2) {
    sampleStd(nus, fit.nu_std);
    sampleStd(betas, fit.beta1_std);
  } else {
    fit.message = "bootstrap: fewer than 2 resamples could be fitted; no uncertainty";
  }
  return fit;
}

void collapseCoordinates(const std::vector<double>& L, const std::vector<double>& alpha_eff,
                         const std::vector<double>& R, double alpha_c_inf, double nu, double beta1,
                         std::vector<double>* X, std::vector<double>* Y) {
  if (X) X->clear();
  if (Y) Y->clear();
  if (L.size() != alpha_eff.size() || R.size() != alpha_eff.size() || nu == 0.0) return;
  const std::size_t n = L.size();
  if (X) X->resize(n);
  if (Y) Y->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (X) (*X)[i] = (alpha_eff[i] - alpha_c_inf) * std::pow(L[i], 1.0 / nu);
    if (Y) (*Y)[i] = R[i] * std::pow(L[i], beta1 / nu);
  }
}

PowerLawFit fitPowerLaw(const std::vector<double>& x, const std::vector<double>& y,
                        const std::vector<double>& weights) {
  PowerLawFit fit;
  if (x.size() != y.size() || (!weights.empty() && weights.size() != x.size())) return fit;
  std::vector<double> u, v, w;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (x[i] > 0.0 && y[i] > 0.0 && std::isfinite(x[i]) && std::isfinite(y[i])) {
      if (!weights.empty() && !(weights[i] > 0.0 && std::isfinite(weights[i]))) return fit;
      u.push_back(std::log(x[i]));
      v.push_back(std::log(y[i]));
      w.push_back(weights.empty() ? 1.0 : weights[i]);
    }
  }
  const int n = static_cast<int>(u.size());
  fit.n = n;
  fit.weighted = !weights.empty();
  if (n < 3) return fit;
  // Centred sums: the slope is Sxy / Sxx about the (weighted) means, which stays accurate when ln x is far
  // from 0.
  double sw = 0.0, mu = 0.0, mv = 0.0;
  for (int i = 0; i < n; ++i) {
    sw += w[i];
    mu += w[i] * u[i];
    mv += w[i] * v[i];
  }
  mu /= sw;
  mv /= sw;
  double sxx = 0.0, sxy = 0.0;
  for (int i = 0; i < n; ++i) {
    sxx += w[i] * (u[i] - mu) * (u[i] - mu);
    sxy += w[i] * (u[i] - mu) * (v[i] - mv);
  }
  if (!(sxx > 1e-300 * sw)) return fit;
  const double p = sxy / sxx, lnA = mv - p * mu;
  double rss = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r = v[i] - lnA - p * u[i];
    rss += w[i] * r * r;
  }
  const double s2 = rss / (n - 2);
  fit.p = p;
  fit.A = std::exp(lnA);
  fit.p_std = std::sqrt(s2 / sxx);
  fit.A_std = fit.A * std::sqrt(s2 * (1.0 / sw + mu * mu / sxx));
  fit.rss = rss;
  fit.ok = std::isfinite(p) && std::isfinite(lnA);
  return fit;
}

}  // namespace runout::analysis
