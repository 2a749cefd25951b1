#include "pipeline/results_file.h"

#include <unistd.h>

#include <array>
#include <ctime>

namespace runout::pipeline {

namespace {

void push3(std::vector<double>& out, const engine::Vec3& v) { out.insert(out.end(), {v.x(), v.y(), v.z()}); }

h5io::GrainTable grainTable(const engine::World& w) {
  h5io::GrainTable g;
  const int n = w.size();
  g.shape = w.shape == engine::GrainShape::kSpheroPolyhedron ? h5io::GrainShape::kSpheroPolyhedron
                                                             : h5io::GrainShape::kSphere;
  for (int k = 0; k < n; ++k) {
    g.id.push_back(k);
    g.mass_kg.push_back(w.mass[k]);
    g.volume_m3.push_back(w.volume[k]);
    g.bound_radius_m.push_back(w.bound_radius[k]);
    g.radius_m.push_back(w.radius[k]);
    push3(g.inertia_kg_m2, w.inertia[k]);
  }
  if (g.shape != h5io::GrainShape::kSpheroPolyhedron) return g;
  const engine::ShapeTable& s = w.shapes;
  g.vertex_offset.assign(s.vert_begin.begin(), s.vert_begin.end());
  for (const engine::Vec3& v : s.vert_body) push3(g.vertices_m, v);
  g.face_offset.assign(s.face_begin.begin(), s.face_begin.end());
  g.face_vertex_offset.assign(s.face_vert_begin.begin(), s.face_vert_begin.end());
  g.face_vertices.assign(s.face_vert.begin(), s.face_vert.end());
  return g;
}

h5io::Snapshot snapshot(const engine::GrainSnapshot& s) {
  h5io::Snapshot out;
  out.t_s = s.t_s;
  for (const engine::Vec3& v : s.x) push3(out.x_m, v);
  for (const engine::Quat& q : s.q) out.q.insert(out.q.end(), {q.w(), q.x(), q.y(), q.z()});
  for (const engine::Vec3& v : s.v) push3(out.v_m_s, v);
  for (const engine::Vec3& v : s.omega) push3(out.omega_1_s, v);
  return out;
}

h5io::Series series(const std::vector<engine::SeriesSample>& samples, const JobAnalysis& a) {
  h5io::Series s;
  for (const engine::SeriesSample& x : samples) {
    s.t_s.push_back(x.t_s);
    s.ke_trans_J.push_back(x.ke_trans_J);
    s.ke_rot_J.push_back(x.ke_rot_J);
    s.potential_J.push_back(x.potential_J);
    s.elastic_J.push_back(x.elastic_J);
    s.dissipated_damping_J.push_back(x.dissipated_damping_J);
    s.dissipated_friction_J.push_back(x.dissipated_friction_J);
    s.dissipated_rolling_J.push_back(x.dissipated_rolling_J);
    s.front_radius_m.push_back(x.front_radius_m);
    s.active_contacts.push_back(x.active_contacts);
  }
  if (a.energy) {
    const analysis::EnergyBudget& e = *a.energy;
    h5io::Series::Budget& b = s.budget.emplace();
    b.initial_J = e.initial_J;
    b.released_J = e.released_J;
    b.max_residual_J = e.max_residual_J;
    b.dissipated_J = e.dissipated_J;
    b.closure_rel = e.closure_rel;
    b.damping_fraction = e.damping_fraction;
    b.friction_fraction = e.friction_fraction;
    b.rolling_fraction = e.rolling_fraction;
  }
  return s;
}

}  // namespace

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf.data();
}

std::string hostName() {
  std::array<char, 256> buf{};
  if (::gethostname(buf.data(), buf.size() - 1) != 0) return "";
  return buf.data();
}

h5io::ResultsFile toResultsFile(const proto::ColumnConfig& c, const engine::ColumnRun& run,
                                const JobAnalysis& a, const std::string& summary_json) {
  h5io::ResultsFile r;
  h5io::Provenance& p = r.provenance;
  p.config_json = proto::encodeColumnConfig(c);
  p.summary_json = summary_json;
  p.runout_version = RUNOUT_VERSION;
  p.engine_version = RUNOUT_VERSION;  // the engine is built with the rest of the project
  p.seed = c.seed;
  p.host = hostName();
  p.created_at = utcNow();
  p.run_status = engine::runStatusName(run.status);
  p.dt_s = run.dt_s;
  p.end_time_s = run.end_time_s;
  p.wall_s = run.wall_s;

  r.grains = grainTable(run.scene.world);
  for (const engine::GrainSnapshot& s : run.record.snapshots) r.snapshots.push_back(snapshot(s));
  if (c.series_interval_s > 0.0) r.series = series(run.record.series, a);

  h5io::RunoutHistogram& h = r.runout.emplace();
  h.r_m = a.runout.r_m;
  h.p_dm_1_m = a.runout.p_dm;
  h.count.assign(a.runout.count.begin(), a.runout.count.end());
  h.bin_width_m = a.runout_settings.bin_width_m;
  h.threshold = a.runout_settings.threshold;
  h.R_inf_m = a.runout.R_inf_m;
  h.R_i_m = c.R_i_m;
  h.n_total = a.runout.n_total;

  h5io::DepositProfile& pr = r.profile.emplace();
  pr.r_m = a.profile.r_m;
  pr.h_m = a.profile.h_m;
  pr.count.assign(a.profile.count.begin(), a.profile.count.end());
  pr.bin_width_m = a.runout_settings.bin_width_m;

  if (run.record.contacts) {
    const engine::ContactSnapshot& s = *run.record.contacts;
    h5io::ContactSnapshot& cs = r.contacts.emplace();
    cs.t_s = s.t_s;
    for (const engine::ContactRecord& k : s.contacts) {
      cs.i.push_back(k.i);
      cs.j.push_back(k.j);
      push3(cs.point_m, k.point);
      push3(cs.force_N, k.force);
      cs.overlap_m.push_back(k.overlap_m);
    }
  }
  if (a.correlation) {
    const CorrelationResult& s = *a.correlation;
    h5io::Correlation& cr = r.correlation.emplace();
    cr.z_m = s.g.z_m;
    cr.g = s.g.g;
    cr.pairs.assign(s.g.pairs.begin(), s.g.pairs.end());
    cr.t_s = s.t_s;
    cr.dt_s = s.dt_s;
    cr.mean_abs_dz_m = s.g.mean_abs_dz_m;
    cr.A = s.fit.A;
    cr.xi_m = s.fit.xi;
    cr.H_t_m = s.H_t_m;
    cr.xi_over_H_t = s.xi_over_H_t();
    cr.fit_ok = s.fit.ok;
  }
  if (a.force_network) {
    const ForceNetworkResult& s = *a.force_network;
    h5io::ForceNetwork& f = r.force_network.emplace();
    f.t_s = s.t_s;
    f.mean_force_N = s.network.mean_force_N;
    f.n_links = s.network.n_links;
    f.n_walls = s.network.n_walls;
    f.n_strong = s.network.n_strong;
    f.h_s_m = s.network.h_s_m;
    f.strong_top_m = s.network.strong_top_m;
    f.H_t_m = s.H_t_m;
    f.ok = s.network.ok;
    f.message = s.network.message;
    f.layer_z_m = s.network.layer_z_m;
    for (bool b : s.network.layer_spanned) f.layer_spanned.push_back(b ? 1 : 0);
    for (const PairForce& pf : s.pairs) {
      f.link_i.push_back(pf.i);
      f.link_j.push_back(pf.j);
      f.link_force_N.push_back(pf.f_N);
    }
  }
  if (run.scene.params.rough_floor.sphere_radius_m > 0.0) {
    // The layer is a pure function of its def: the same bits the solver read (test_rough_floor checks it).
    const engine::RoughFloorLattice lattice(run.scene.params.rough_floor);
    h5io::FixedLayer& f = r.floor.emplace();
    f.extent_m = lattice.def().extent_m;
    for (const engine::Vec3& x : lattice.sites()) push3(f.x_m, x);
    f.radius_m.assign(lattice.sites().size(), lattice.sphereRadius());
  }
  return r;
}

}  // namespace runout::pipeline
