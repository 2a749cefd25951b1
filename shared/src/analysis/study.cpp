#include "shared/analysis/study.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace runout::analysis {
namespace {

/// Two sizes are the same when they agree to 1e-6 relative (they come from R_i_m / d_m).
bool sameSize(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b)); }

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

PointMean meansOf(const StudyPoint& p) {
  PointMean m;
  m.L = p.L;
  m.alpha_eff = replicateStats(p.alpha_eff);
  m.R = replicateStats(p.R);
  m.xi = replicateStats(p.xi_over_H_t);
  return m;
}

/// 1 / se(ln y)^2 of a mean (se(ln y) = se(y) / y by the delta method), or 0 when the mean has no error.
double inverseVariance(const ReplicateStats& s) {
  if (!(s.n >= 2) || !(s.se > 0.0) || !(s.mean > 0.0)) return 0.0;
  const double rel = s.se / s.mean;
  return 1.0 / (rel * rel);
}

/// The relative variance (sd / mean)^2 pooled over `stats` with n - 1 degrees of freedom each; 0 when no
/// point has two replicates or all agree exactly.
double pooledRelativeVariance(const std::vector<const ReplicateStats*>& stats) {
  double q = 0.0, dof = 0.0;
  for (const ReplicateStats* s : stats) {
    if (s->n < 2 || !(s->mean > 0.0) || !std::isfinite(s->sd)) continue;
    const double rel = s->sd / s->mean;
    q += (s->n - 1) * rel * rel;
    dof += s->n - 1;
  }
  return dof > 0.0 ? q / dof : 0.0;
}

/// The weights of `stats` under `mode` (0 where a point cannot be weighted).
std::vector<double> weightsOf(Weighting mode, const std::vector<const ReplicateStats*>& stats) {
  std::vector<double> w(stats.size(), 0.0);
  if (mode == Weighting::kStandardError) {
    for (std::size_t i = 0; i < stats.size(); ++i) w[i] = inverseVariance(*stats[i]);
  } else if (mode == Weighting::kPooled) {
    const double v = pooledRelativeVariance(stats);
    if (v > 0.0)
      for (std::size_t i = 0; i < stats.size(); ++i) w[i] = stats[i]->n >= 1 ? stats[i]->n / v : 0.0;
  }
  return w;
}

/// What a fit's weights are: the mode's formula when every point has a weight, else "none (why)".
std::string weightNote(Weighting mode, const std::vector<double>& w) {
  if (mode == Weighting::kNone) return "none (unweighted by request)";
  if (w.empty()) return "none (no points)";
  const auto missing = std::count(w.begin(), w.end(), 0.0);
  if (missing == 0) return mode == Weighting::kPooled ? "n/s_pooled^2" : "1/se^2";
  if (mode == Weighting::kPooled) return "none (no point has two replicates with a spread: nothing to pool)";
  return "none (" + std::to_string(missing) + " of " + std::to_string(w.size()) +
         " points have no error: one replicate, or replicates that agree exactly)";
}

bool weightsUsable(const std::string& note) { return note.rfind("none", 0) != 0; }

/// Every fit of fitStudy on f.means, with f.sizes' point lists and f.w_R, f.w_xi already set. Returns false
/// when require_law is set and the size law gave no alpha_c_inf (the collapse and xi fits are then skipped).
bool fitOnMeans(StudyFit& f, const StudySettings& s, int n_boot, bool require_law) {
  for (StudySize& z : f.sizes) {
    std::vector<double> a, R, w;
    for (int i : z.points) {
      a.push_back(f.means[i].alpha_eff.mean);
      R.push_back(f.means[i].R.mean);
      w.push_back(f.w_R[i]);
    }
    z.weights = weightNote(s.weighting, w);
    if (!weightsUsable(z.weights)) w.clear();
    z.fit = fitBreakPoint(a, R, w);
    z.boot = BreakPointBootstrap{};
    if (z.fit.ok && n_boot > 0) z.boot = bootstrapBreakPoint(a, R, n_boot, s.seed, w);
  }
  std::vector<double> L, ac, Rc;
  for (const StudySize& z : f.sizes) {
    if (!z.fit.ok) continue;
    L.push_back(z.L);
    ac.push_back(z.fit.alpha_c);
    Rc.push_back(z.fit.R_c);
  }
  f.alpha_c_law = PowerLawOffsetFit{};
  f.R_c_law = PowerLawOffsetFit{};
  if (L.size() >= 4) {
    f.alpha_c_law = fitPowerLawOffset(L, ac);
    f.R_c_law = fitPowerLawOffset(L, Rc);
  }
  if (std::isfinite(s.alpha_c_inf)) {
    f.alpha_c_inf = s.alpha_c_inf;
    f.alpha_c_inf_source = "setting";
  } else if (f.alpha_c_law.ok && f.alpha_c_law.c_inf > 0.0) {
    f.alpha_c_inf = f.alpha_c_law.c_inf;
    f.alpha_c_inf_source = "size law";
  } else {
    if (require_law) return false;
    f.alpha_c_inf = 0.2;
    f.alpha_c_inf_source = "paper";
  }
  std::vector<double> cl, ca, cr;
  for (const StudySize& z : f.sizes) {
    for (int i : z.points) {
      cl.push_back(f.means[i].L);
      ca.push_back(f.means[i].alpha_eff.mean);
      cr.push_back(f.means[i].R.mean);
    }
  }
  if (f.sizes.size() >= 2) {
    f.collapse = fitScalingCollapse(cl, ca, cr, f.alpha_c_inf, n_boot, s.seed, s.collapse);
  } else {
    f.collapse = ScalingCollapseFit{};
    f.collapse.message = "the collapse needs runs of at least 2 column sizes";
  }
  std::vector<double> xx, xy, xw;
  for (const StudySize& z : f.sizes) {
    for (int i : z.points) {
      const PointMean& m = f.means[i];
      if (m.xi.n >= 1 && m.alpha_eff.mean > f.alpha_c_inf) {
        xx.push_back(m.alpha_eff.mean - f.alpha_c_inf);
        xy.push_back(m.xi.mean);
        xw.push_back(f.w_xi[i]);
      }
    }
  }
  f.xi_points = static_cast<int>(xx.size());
  f.xi_weights = weightNote(s.weighting, xw);
  if (!weightsUsable(f.xi_weights)) xw.clear();
  f.xi_law = PowerLawFit{};
  if (xx.size() >= 3) f.xi_law = fitPowerLaw(xx, xy, xw);
  return true;
}

struct Accumulator {
  std::vector<double> v;
  void add(bool ok, double x) {
    if (ok && std::isfinite(x)) v.push_back(x);
  }
  Spread spread() const {
    Spread s;
    s.n_ok = static_cast<int>(v.size());
    if (v.empty()) return s;
    double m = 0.0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    s.mean = m;
    if (v.size() < 2) return s;
    double q = 0.0;
    for (double x : v) q += (x - m) * (x - m);
    s.sd = std::sqrt(q / static_cast<double>(v.size() - 1));
    return s;
  }
};

}  // namespace

const char* weightingName(Weighting w) {
  switch (w) {
    case Weighting::kNone:
      return "none";
    case Weighting::kStandardError:
      return "se";
    case Weighting::kPooled:
      return "pooled";
  }
  return "?";
}

StudyFit fitStudy(const std::vector<StudyPoint>& points, const StudySettings& settings) {
  StudyFit f;
  for (const StudyPoint& p : points) f.means.push_back(meansOf(p));
  for (int i = 0; i < static_cast<int>(points.size()); ++i) {
    auto it = std::find_if(f.sizes.begin(), f.sizes.end(),
                           [&](const StudySize& z) { return sameSize(z.L, points[i].L); });
    if (it == f.sizes.end()) {
      f.sizes.push_back(StudySize{});
      f.sizes.back().L = points[i].L;
      it = f.sizes.end() - 1;
    }
    it->points.push_back(i);
  }
  std::sort(f.sizes.begin(), f.sizes.end(), [](const StudySize& a, const StudySize& b) { return a.L < b.L; });
  for (StudySize& z : f.sizes) {
    std::stable_sort(z.points.begin(), z.points.end(),
                     [&](int a, int b) { return f.means[a].alpha_eff.mean < f.means[b].alpha_eff.mean; });
  }
  // Weights, from the original replicates (held fixed by bootstrapStudy): the break point's per size, the xi
  // law's over the study.
  f.w_R.assign(points.size(), 0.0);
  for (const StudySize& z : f.sizes) {
    std::vector<const ReplicateStats*> stats;
    for (int i : z.points) stats.push_back(&f.means[i].R);
    const std::vector<double> w = weightsOf(settings.weighting, stats);
    for (std::size_t k = 0; k < z.points.size(); ++k) f.w_R[z.points[k]] = w[k];
  }
  {
    std::vector<const ReplicateStats*> stats;
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < f.means.size(); ++i) {
      if (f.means[i].xi.n >= 1) {
        stats.push_back(&f.means[i].xi);
        idx.push_back(i);
      }
    }
    f.w_xi.assign(points.size(), 0.0);
    const std::vector<double> w = weightsOf(settings.weighting, stats);
    for (std::size_t k = 0; k < idx.size(); ++k) f.w_xi[idx[k]] = w[k];
  }
  fitOnMeans(f, settings, settings.n_boot_points, false);
  return f;
}

StudyBootstrap bootstrapStudy(const std::vector<StudyPoint>& points, const StudyFit& fit,
                              const StudySettings& settings) {
  StudyBootstrap out;
  out.sizes.resize(fit.sizes.size());
  for (const StudyPoint& p : points) out.replicated_points += p.R.size() >= 2 ? 1 : 0;
  if (settings.n_boot_replicates <= 0) {
    out.message = "no resamples asked for (--bootstrap 0)";
    return out;
  }
  if (out.replicated_points == 0) {
    out.message = "no point has more than one replicate: nothing to resample (run a sweep with --seeds N)";
    return out;
  }
  if (fit.means.size() != points.size()) {
    out.message = "the fit is not of these points";
    return out;
  }
  out.n_boot = settings.n_boot_replicates;
  const bool law_source = fit.alpha_c_inf_source == "size law";
  std::mt19937_64 rng(settings.seed);
  std::vector<std::array<Accumulator, 4>> size_acc(fit.sizes.size());
  Accumulator lc, la, lb, rc, ra, rb, nu, beta1, zeta;
  StudyFit r = fit;  // the sizes' point lists and the weights stay; the means are redrawn
  StudyPoint drawn;
  for (int k = 0; k < settings.n_boot_replicates; ++k) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      const StudyPoint& p = points[i];
      const std::size_t n = p.R.size();
      if (n < 2) continue;
      drawn.alpha_eff.resize(n);
      drawn.R.resize(n);
      drawn.xi_over_H_t.assign(n, std::numeric_limits<double>::quiet_NaN());
      for (std::size_t j = 0; j < n; ++j) {
        const std::size_t m =
            std::min(n - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n)));
        drawn.alpha_eff[j] =
            m < p.alpha_eff.size() ? p.alpha_eff[m] : std::numeric_limits<double>::quiet_NaN();
        drawn.R[j] = p.R[m];
        if (m < p.xi_over_H_t.size()) drawn.xi_over_H_t[j] = p.xi_over_H_t[m];
      }
      drawn.L = p.L;
      r.means[i] = meansOf(drawn);
    }
    const bool rest = fitOnMeans(r, settings, 0, law_source);
    for (std::size_t z = 0; z < r.sizes.size(); ++z) {
      const BreakPointFit& b = r.sizes[z].fit;
      size_acc[z][0].add(b.ok, b.alpha_c);
      size_acc[z][1].add(b.ok, b.R_c);
      size_acc[z][2].add(b.ok, b.slope_below);
      size_acc[z][3].add(b.ok, b.slope_above);
    }
    lc.add(r.alpha_c_law.ok, r.alpha_c_law.c_inf);
    la.add(r.alpha_c_law.ok, r.alpha_c_law.a);
    lb.add(r.alpha_c_law.ok, r.alpha_c_law.b);
    rc.add(r.R_c_law.ok, r.R_c_law.c_inf);
    ra.add(r.R_c_law.ok, r.R_c_law.a);
    rb.add(r.R_c_law.ok, r.R_c_law.b);
    if (!rest) continue;
    nu.add(r.collapse.ok, r.collapse.nu);
    beta1.add(r.collapse.ok, r.collapse.beta1);
    zeta.add(r.xi_law.ok, -r.xi_law.p);
  }
  for (std::size_t z = 0; z < fit.sizes.size(); ++z) {
    out.sizes[z] = SizeSpread{size_acc[z][0].spread(), size_acc[z][1].spread(), size_acc[z][2].spread(),
                              size_acc[z][3].spread()};
  }
  out.alpha_c_law_c_inf = lc.spread();
  out.alpha_c_law_a = la.spread();
  out.alpha_c_law_b = lb.spread();
  out.R_c_law_c_inf = rc.spread();
  out.R_c_law_a = ra.spread();
  out.R_c_law_b = rb.spread();
  out.nu = nu.spread();
  out.beta1 = beta1.spread();
  out.zeta = zeta.spread();
  out.ok = true;
  return out;
}

}  // namespace runout::analysis
