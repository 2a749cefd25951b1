#include "shared/analysis/fits.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <unsupported/Eigen/NonLinearOptimization>

namespace runout::analysis {
namespace {

struct Segments {
  double log_Rc = 0.0, s1 = 0.0, s2 = 0.0, rss = std::numeric_limits<double>::infinity();
};

// Profile least squares for a fixed break u_c = log alpha_c: the model c + s1 min(u - u_c, 0) +
// s2 max(u - u_c, 0) is linear in (c, s1, s2). w: a weight per point (empty: all 1).
Segments solveSegments(const std::vector<double>& u, const std::vector<double>& v,
                       const std::vector<double>& w, double u_c) {
  // Normal equations in plain scalars, solved by Cramer's rule: the columns (1, min(du, 0), max(du, 0))
  // are O(1) in log space, so a 3x3 solve is well conditioned, and this runs a few hundred times per fit
  // (and per bootstrap resample), where a dynamic Eigen QR dominated the cost (seconds in debug builds).
  double m00 = 0, m01 = 0, m02 = 0, m11 = 0, m22 = 0, r0 = 0, r1 = 0, r2 = 0;  // min*max = 0: m12 = 0
  for (std::size_t i = 0; i < u.size(); ++i) {
    const double du = u[i] - u_c;
    const double lo = std::min(du, 0.0), hi = std::max(du, 0.0);
    const double wi = w.empty() ? 1.0 : w[i];
    m00 += wi;
    m01 += wi * lo;
    m02 += wi * hi;
    m11 += wi * lo * lo;
    m22 += wi * hi * hi;
    r0 += wi * v[i];
    r1 += wi * lo * v[i];
    r2 += wi * hi * v[i];
  }
  Segments s;
  // det of [[m00 m01 m02] [m01 m11 0] [m02 0 m22]]
  const double det = m00 * m11 * m22 - m01 * m01 * m22 - m02 * m02 * m11;
  if (!(std::abs(det) > 1e-12 * std::max(1.0, m00 * m11 * m22))) return s;
  const double p0 = (r0 * m11 * m22 - m01 * r1 * m22 - m02 * m11 * r2) / det;
  const double p1 = (r1 - m01 * p0) / m11;
  const double p2 = (r2 - m02 * p0) / m22;
  if (!std::isfinite(p0) || !std::isfinite(p1) || !std::isfinite(p2)) return s;
  s.log_Rc = p0;
  s.s1 = p1;
  s.s2 = p2;
  // Residuals recomputed directly: v.v - p.(A^T v) would cancel catastrophically for a near-exact fit.
  double rss = 0.0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    const double du = u[i] - u_c;
    const double r = p0 + p1 * std::min(du, 0.0) + p2 * std::max(du, 0.0) - v[i];
    rss += (w.empty() ? 1.0 : w[i]) * r * r;
  }
  s.rss = rss;
  return s;
}

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

// Residuals and Jacobian of y - (c + a x^b) for Eigen's LevenbergMarquardt.
struct PowerLawFunctor {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const std::vector<double>* x;
  const std::vector<double>* y;

  int inputs() const { return 3; }
  int values() const { return static_cast<int>(x->size()); }

  int operator()(const Eigen::VectorXd& p, Eigen::VectorXd& f) const {
    for (int i = 0; i < values(); ++i) f(i) = p(0) + p(1) * std::pow((*x)[i], p(2)) - (*y)[i];
    return 0;
  }
  int df(const Eigen::VectorXd& p, Eigen::MatrixXd& J) const {
    for (int i = 0; i < values(); ++i) {
      const double xb = std::pow((*x)[i], p(2));
      J(i, 0) = 1.0;
      J(i, 1) = xb;
      J(i, 2) = p(1) * xb * std::log((*x)[i]);
    }
    return 0;
  }
};

}  // namespace

BreakPointFit fitBreakPoint(const std::vector<double>& alpha_eff, const std::vector<double>& R,
                            const std::vector<double>& weights) {
  BreakPointFit fit;
  if (alpha_eff.size() != R.size() || (!weights.empty() && weights.size() != R.size())) {
    fit.message = "alpha_eff, R and the weights differ in size";
    return fit;
  }
  std::vector<double> u, v, w;
  for (std::size_t i = 0; i < R.size(); ++i) {
    if (alpha_eff[i] > 0.0 && R[i] > 0.0 && std::isfinite(alpha_eff[i]) && std::isfinite(R[i])) {
      if (!weights.empty() && !(weights[i] > 0.0 && std::isfinite(weights[i]))) {
        fit.message = "weights must be finite and > 0";
        return fit;
      }
      u.push_back(std::log(alpha_eff[i]));
      v.push_back(std::log(R[i]));
      if (!weights.empty()) w.push_back(weights[i]);
    }
  }
  fit.weighted = !w.empty();
  fit.n = static_cast<int>(u.size());
  if (fit.n < 4) {
    fit.message = "needs at least 4 points with alpha_eff > 0 and R > 0";
    return fit;
  }
  // The break lies between the second-smallest and second-largest distinct alpha_eff, so that each segment
  // has two points of its own; a break outside the data would leave a slope undetermined.
  std::vector<double> su = u;
  std::sort(su.begin(), su.end());
  su.erase(std::unique(su.begin(), su.end()), su.end());
  if (su.size() < 4) {
    fit.message = "needs at least 4 distinct alpha_eff";
    return fit;
  }
  const double lo = su[1], hi = su[su.size() - 2];
  constexpr int kGrid = 200;
  double best_u = lo;
  Segments best;
  for (int g = 0; g <= kGrid; ++g) {
    const double uc = lo + (hi - lo) * g / kGrid;
    const Segments s = solveSegments(u, v, w, uc);
    if (s.rss < best.rss) {
      best = s;
      best_u = uc;
    }
  }
  // The profile RSS is piecewise smooth in u_c; refine inside the bracketing grid cells.
  const double step = (hi - lo) / kGrid;
  double a = std::max(lo, best_u - step), b = std::min(hi, best_u + step);
  const double gr = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - gr * (b - a), d = a + gr * (b - a);
  double fc = solveSegments(u, v, w, c).rss, fd = solveSegments(u, v, w, d).rss;
  for (int it = 0; it < 60; ++it) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - gr * (b - a);
      fc = solveSegments(u, v, w, c).rss;
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + gr * (b - a);
      fd = solveSegments(u, v, w, d).rss;
    }
  }
  const double um = 0.5 * (a + b);
  const Segments sm = solveSegments(u, v, w, um);
  if (sm.rss < best.rss) {
    best = sm;
    best_u = um;
  }
  if (!std::isfinite(best.rss)) {
    fit.message = "degenerate data: least squares failed";
    return fit;
  }
  fit.alpha_c = std::exp(best_u);
  fit.R_c = std::exp(best.log_Rc);
  fit.slope_below = best.s1;
  fit.slope_above = best.s2;
  fit.rss = best.rss;
  fit.ok = true;
  return fit;
}

BreakPointBootstrap bootstrapBreakPoint(const std::vector<double>& alpha_eff, const std::vector<double>& R,
                                        int n_boot, std::uint64_t seed, const std::vector<double>& weights) {
  BreakPointBootstrap out;
  const std::size_t n = std::min(alpha_eff.size(), R.size());
  if (n == 0 || n_boot <= 0 || (!weights.empty() && weights.size() != n)) return out;
  std::mt19937_64 rng(seed);
  std::vector<double> ac, rc, xa(n), xr(n), xw(weights.empty() ? 0 : n);
  for (int k = 0; k < n_boot; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j =
          std::min(n - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n)));
      xa[i] = alpha_eff[j];
      xr[i] = R[j];
      if (!xw.empty()) xw[i] = weights[j];
    }
    const BreakPointFit f = fitBreakPoint(xa, xr, xw);
    if (!f.ok) continue;
    ac.push_back(f.alpha_c);
    rc.push_back(f.R_c);
  }
  out.n_ok = static_cast<int>(ac.size());
  if (out.n_ok < 2) return out;
  auto meanStd = [](const std::vector<double>& s, double& m, double& sd) {
    m = 0.0;
    for (double x : s) m += x;
    m /= static_cast<double>(s.size());
    double q = 0.0;
    for (double x : s) q += (x - m) * (x - m);
    sd = std::sqrt(q / static_cast<double>(s.size() - 1));
  };
  meanStd(ac, out.alpha_c_mean, out.alpha_c_std);
  meanStd(rc, out.R_c_mean, out.R_c_std);
  out.ok = true;
  return out;
}

PowerLawOffsetFit fitPowerLawOffset(const std::vector<double>& x, const std::vector<double>& y) {
  PowerLawOffsetFit fit;
  const int n = static_cast<int>(x.size());
  if (n < 4 || y.size() != x.size()) return fit;
  for (double xi : x)
    if (!(xi > 0.0)) return fit;
  // Initial guess: for fixed b the model is linear in (c_inf, a).
  Eigen::Vector3d p0(0.0, 0.0, 0.0);
  double best = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd Y(n);
  for (int i = 0; i < n; ++i) Y(i) = y[i];
  for (int g = 0; g <= 600; ++g) {
    const double b = -3.0 + 0.01 * g;
    if (std::abs(b) < 1e-9) continue;  // x^0 is collinear with the offset
    for (int i = 0; i < n; ++i) {
      A(i, 0) = 1.0;
      A(i, 1) = std::pow(x[i], b);
    }
    const Eigen::Vector2d q = A.colPivHouseholderQr().solve(Y);
    const double r = (A * q - Y).squaredNorm();
    if (q.allFinite() && r < best) {
      best = r;
      p0 = Eigen::Vector3d(q(0), q(1), b);
    }
  }
  if (!std::isfinite(best)) return fit;
  PowerLawFunctor functor{&x, &y};
  Eigen::VectorXd p = p0;
  Eigen::LevenbergMarquardt<PowerLawFunctor> lm(functor);
  const auto status = lm.minimize(p);
  Eigen::VectorXd f(n);
  functor(p, f);
  double rss = f.squaredNorm();
  if (status == Eigen::LevenbergMarquardtSpace::ImproperInputParameters || !p.allFinite() || !(rss <= best)) {
    p = p0;  // LM did not improve on the grid; keep the grid optimum
    rss = best;
  }
  fit.c_inf = p(0);
  fit.a = p(1);
  fit.b = p(2);
  fit.rss = rss;
  fit.ok = std::isfinite(rss);
  return fit;
}

}  // namespace runout::analysis
