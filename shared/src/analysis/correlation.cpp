#include "shared/analysis/correlation.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <unsupported/Eigen/NonLinearOptimization>

namespace runout::analysis {
namespace {

// Residuals A exp(-z / xi) - G and their Jacobian for Eigen's LevenbergMarquardt; p = (A, xi).
struct ExpFunctor {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const std::vector<double>* z;
  const std::vector<double>* g;

  int inputs() const { return 2; }
  int values() const { return static_cast<int>(z->size()); }

  int operator()(const Eigen::VectorXd& p, Eigen::VectorXd& f) const {
    for (int i = 0; i < values(); ++i) f(i) = p(0) * std::exp(-(*z)[i] / p(1)) - (*g)[i];
    return 0;
  }
  int df(const Eigen::VectorXd& p, Eigen::MatrixXd& J) const {
    for (int i = 0; i < values(); ++i) {
      const double e = std::exp(-(*z)[i] / p(1));
      J(i, 0) = e;
      J(i, 1) = p(0) * e * (*z)[i] / (p(1) * p(1));
    }
    return 0;
  }
};

}  // namespace

DisplacementCorrelation displacementCorrelation(const std::vector<double>& z, const std::vector<double>& x,
                                                const std::vector<double>& y, const std::vector<double>& dz,
                                                double d, int K) {
  DisplacementCorrelation out;
  const std::size_t n = z.size();
  if (!(d > 0.0) || K < 1 || x.size() != n || y.size() != n || dz.size() != n) return out;
  out.z_m.resize(K);
  for (int k = 0; k < K; ++k) out.z_m[k] = (k + 1) * d;
  out.g.assign(K, 0.0);
  out.pairs.assign(K, 0);
  if (n < 2) return out;
  for (double v : dz) out.mean_abs_dz_m += std::abs(v);
  out.mean_abs_dz_m /= static_cast<double>(n);

  // Sorted by height, each grain only meets the grains above it within the last bin's upper edge,
  // which keeps the pair loop near O(N K) for a packing instead of O(N^2).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return z[a] < z[b]; });
  const double z_max = (K + 0.5) * d;
  const double r2_max = 0.25 * d * d;
  std::vector<double> sum(K, 0.0);
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = order[a];
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::size_t j = order[b];
      const double dzij = z[j] - z[i];
      if (dzij > z_max) break;
      const double hx = x[j] - x[i], hy = y[j] - y[i];
      if (hx * hx + hy * hy > r2_max) continue;
      // Bin k holds (k d - d/2, k d + d/2]; k = 0 (|z_ij| <= d/2) is not reported.
      const int k = static_cast<int>(std::ceil(dzij / d - 0.5));
      if (k < 1 || k > K) continue;
      sum[k - 1] += dz[i] * dz[j];
      ++out.pairs[k - 1];
    }
  }
  const double norm = out.mean_abs_dz_m * out.mean_abs_dz_m;
  for (int k = 0; k < K; ++k)
    if (out.pairs[k] > 0 && norm > 0.0) out.g[k] = sum[k] / static_cast<double>(out.pairs[k]) / norm;
  return out;
}

ExponentialFit fitExponential(const std::vector<double>& z, const std::vector<double>& G) {
  ExponentialFit fit;
  if (z.size() != G.size()) return fit;
  // Initial guess: log G = log A - z / xi on the positive values.
  double sw = 0, sz = 0, sl = 0, szz = 0, szl = 0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    if (!(G[i] > 0.0) || !std::isfinite(z[i])) continue;
    const double l = std::log(G[i]);
    sw += 1;
    sz += z[i];
    sl += l;
    szz += z[i] * z[i];
    szl += z[i] * l;
  }
  const double den = sw * szz - sz * sz;
  if (sw < 2 || !(std::abs(den) > 0.0)) return fit;
  const double slope = (sw * szl - sz * sl) / den;
  const double icpt = (sl - slope * sz) / sw;
  if (!(slope < 0.0)) return fit;
  Eigen::VectorXd p(2);
  p << std::exp(icpt), -1.0 / slope;
  const Eigen::VectorXd p0 = p;
  ExpFunctor functor{&z, &G};
  const int n = static_cast<int>(z.size());
  Eigen::VectorXd f(n);
  functor(p0, f);
  const double rss0 = f.squaredNorm();
  Eigen::LevenbergMarquardt<ExpFunctor> lm(functor);
  const auto status = lm.minimize(p);
  functor(p, f);
  double rss = f.squaredNorm();
  if (status == Eigen::LevenbergMarquardtSpace::ImproperInputParameters || !p.allFinite() || !(p(1) > 0.0) ||
      !(rss <= rss0)) {
    p = p0;
    rss = rss0;
  }
  fit.A = p(0);
  fit.xi = p(1);
  fit.rss = rss;
  fit.ok = std::isfinite(rss) && fit.xi > 0.0;
  return fit;
}

}  // namespace runout::analysis
