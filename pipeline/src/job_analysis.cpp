#include "pipeline/job_analysis.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace runout::pipeline {

namespace {

/// Height of the top of every grain above its centre [m] in the orientations q: spheres their radius;
/// sphero-polyhedra the highest core vertex plus the sphero-radius. Every height the summary reports
/// (H_inf, the H_t of the correlation and of the force network) is max(z + top) over the grains.
/// Rejected: z + bound_radius, the first rule. The bounding ball holds a Voronoi cell's farthest corner
/// in any orientation, so it put the top 0.2-0.4 d too high: a flat column of alpha 0.5 at R_i/d 5
/// (H_i = 2.5 d) reported H_inf = 3.09 d, higher than it was built, and every xi / H_t was biased low by
/// the same amount over a small column's height.
std::vector<double> grainTops(const engine::World& w, const std::vector<engine::Quat>& q) {
  std::vector<double> top(w.size());
  for (int k = 0; k < w.size(); ++k) {
    if (w.shape != engine::GrainShape::kSpheroPolyhedron) {
      top[k] = w.radius[k];
      continue;
    }
    double hi = -w.bound_radius[k];
    const engine::Mat3 R = q[k].toRotationMatrix();
    for (int v = w.shapes.vert_begin[k]; v < w.shapes.vert_begin[k + 1]; ++v) {
      hi = std::max(hi, (R * w.shapes.vert_body[v]).z());
    }
    top[k] = hi + w.radius[k];
  }
  return top;
}

/// The column's height [m]: max z + top over the grains, from centres and orientations recorded at some
/// time (non-finite grains left out).
double columnHeight(const engine::World& w, const std::vector<engine::Vec3>& x,
                    const std::vector<engine::Quat>& q) {
  if (x.size() != static_cast<std::size_t>(w.size()) || q.size() != x.size()) return 0.0;
  const std::vector<double> top = grainTops(w, q);
  double h = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (std::isfinite(x[k].z()) && std::isfinite(top[k])) h = std::max(h, x[k].z() + top[k]);
  }
  return h;
}

}  // namespace

std::vector<PairForce> mergePairForces(const std::vector<engine::ContactRecord>& contacts) {
  std::map<std::pair<int, int>, engine::Vec3> sum;
  for (const engine::ContactRecord& c : contacts) {
    if (c.j < 0) continue;  // floor or tube
    if (c.i == c.j) continue;
    const bool swap = c.j < c.i;
    auto [it, inserted] =
        sum.try_emplace(swap ? std::make_pair(c.j, c.i) : std::make_pair(c.i, c.j), engine::Vec3::Zero());
    it->second += swap ? engine::Vec3(-c.force) : c.force;
  }
  std::vector<PairForce> out;
  out.reserve(sum.size());
  for (const auto& [key, f] : sum) out.push_back({key.first, key.second, f.norm()});
  return out;
}

JobAnalysis analyzeRun(const proto::ColumnConfig& c, const engine::ColumnRun& run) {
  JobAnalysis a;
  const engine::World& w = run.scene.world;
  const int n = w.size();
  // Final-state observables over the grains with a finite position: a failed run can stop on a NaN, and
  // one non-finite grain must not take the histogram of the others with it (n_total says how many count).
  const std::vector<double> all_tops = grainTops(w, w.q);
  std::vector<double> x, y, z, radial, tops;
  for (int k = 0; k < n; ++k) {
    const engine::Vec3& p = w.x[k];
    if (!p.allFinite()) continue;
    x.push_back(p.x());
    y.push_back(p.y());
    z.push_back(p.z());
    radial.push_back(std::hypot(p.x(), p.y()));
    tops.push_back(std::isfinite(all_tops[k]) ? all_tops[k] : w.bound_radius[k]);
    a.H_inf_m = std::max(a.H_inf_m, p.z() + tops.back());
  }
  a.runout_settings.bin_width_m = c.runout_bin_rel * c.d_m;
  a.runout_settings.threshold = c.runout_threshold;
  a.runout = analysis::runoutHistogram(radial, a.runout_settings);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const analysis::RunoutSettings rs{kSensitivityBinRel[i] * c.d_m, kSensitivityThreshold[j]};
      a.runout_sensitivity_m[i][j] = analysis::runoutHistogram(radial, rs).R_inf_m;
    }
  }
  a.profile = analysis::depositProfile(x, y, z, tops, a.runout_settings.bin_width_m);

  const engine::RunRecord& rec = run.record;
  if (rec.series.size() >= 2) {
    std::vector<double> kt, kr, pot, el, dd, df, dr;
    for (const engine::SeriesSample& s : rec.series) {
      kt.push_back(s.ke_trans_J);
      kr.push_back(s.ke_rot_J);
      pot.push_back(s.potential_J);
      el.push_back(s.elastic_J);
      dd.push_back(s.dissipated_damping_J);
      df.push_back(s.dissipated_friction_J);
      dr.push_back(s.dissipated_rolling_J);
    }
    analysis::EnergyBudget b = analysis::energyBudget(kt, kr, pot, el, dd, df, dr);
    if (b.ok) a.energy = std::move(b);
  }

  if (rec.correlation && static_cast<int>(rec.correlation->x.size()) == n && n > 0) {
    const engine::GrainSnapshot& s = *rec.correlation;
    CorrelationResult r;
    r.t_s = s.t_s;
    r.dt_s = run.dt_s;
    r.H_t_m = columnHeight(w, s.x, s.q);
    std::vector<double> cx(n), cy(n), cz(n), dz(n);
    for (int k = 0; k < n; ++k) {
      cx[k] = s.x[k].x();
      cy[k] = s.x[k].y();
      cz[k] = s.x[k].z();
      dz[k] = s.v[k].z() * r.dt_s;
    }
    const int K = std::max(1, static_cast<int>(std::ceil(r.H_t_m / c.d_m)));
    r.g = analysis::displacementCorrelation(cz, cx, cy, dz, c.d_m, K);
    std::vector<double> fz, fg;
    for (std::size_t k = 0; k < r.g.z_m.size(); ++k) {
      if (r.g.pairs[k] > 0) {
        fz.push_back(r.g.z_m[k]);
        fg.push_back(r.g.g[k]);
      }
    }
    r.fit = analysis::fitExponential(fz, fg);
    a.correlation = std::move(r);
  }

  if (rec.contacts && static_cast<int>(rec.contacts->x.size()) == n && n > 0) {
    const engine::ContactSnapshot& s = *rec.contacts;
    ForceNetworkResult r;
    r.t_s = s.t_s;
    r.H_t_m = columnHeight(w, s.x, s.q);
    r.pairs = mergePairForces(s.contacts);
    std::vector<analysis::ForceLink> links;
    links.reserve(r.pairs.size());
    for (const PairForce& p : r.pairs) links.push_back({p.i, p.j, p.f_N});
    for (const engine::ContactRecord& cr : s.contacts) {
      if (cr.j < 0) links.push_back({cr.i, cr.j, cr.force.norm()});  // counted as walls, never in the network
    }
    std::vector<double> cx(n), cy(n), cz(n);
    for (int k = 0; k < n; ++k) {
      cx[k] = s.x[k].x();
      cy[k] = s.x[k].y();
      cz[k] = s.x[k].z();
    }
    r.network = analysis::strongForceNetwork(links, cx, cy, cz, c.R_i_m, c.d_m);
    a.force_network = std::move(r);
  }
  return a;
}

}  // namespace runout::pipeline
