// Reading results.h5 (docs/results-format.md): every required object is checked for presence, element
// class and shape; optional groups are read when present.
#include <cstdio>

#include "hdf5_io.h"
#include "shared/h5io/results.h"

namespace runout::h5io {

using detail::Hid;
using detail::readAttr;
using detail::readAttrString;
using detail::readDataset;
using detail::Sink;

namespace {

void readProvenance(Sink& s, hid_t root, ResultsFile& r) {
  Provenance& p = r.provenance;
  p.config_json = readAttrString(s, root, "config_json", "/");
  p.summary_json = readAttrString(s, root, "summary_json", "/");
  p.runout_version = readAttrString(s, root, "runout_version", "/");
  p.engine_version = readAttrString(s, root, "engine_version", "/");
  p.seed = readAttr<std::uint64_t>(s, root, "seed", "/");
  p.host = readAttrString(s, root, "host", "/");
  p.created_at = readAttrString(s, root, "created_at", "/");
  p.run_status = readAttrString(s, root, "run_status", "/");
  p.dt_s = readAttr<double>(s, root, "dt_s", "/");
  p.end_time_s = readAttr<double>(s, root, "end_time_s", "/");
  p.wall_s = readAttr<double>(s, root, "wall_s", "/");
}

/// Grain count and shape from the root attributes (always read: the snapshots need N).
void readGrainHeader(Sink& s, hid_t root, std::int64_t& n, GrainShape& shape) {
  n = readAttr<std::int64_t>(s, root, "n_grains", "/");
  const std::string name = readAttrString(s, root, "grain_shape", "/");
  if (!s.ok()) return;
  if (n < 0) return s.failPlain("/@n_grains is negative");
  if (name == "sphere") {
    shape = GrainShape::kSphere;
  } else if (name == "sphero_polyhedron") {
    shape = GrainShape::kSpheroPolyhedron;
  } else {
    s.failPlain("/@grain_shape \"" + name + "\" is neither \"sphere\" nor \"sphero_polyhedron\"");
  }
}

void readGrains(Sink& s, hid_t root, long long n, GrainTable& g) {
  Hid grp = detail::openGroup(s, root, "grains", "/grains");
  if (!s.ok()) return;
  const hid_t h = grp.get();
  g.id = readDataset<std::int64_t>(s, h, "id", "/grains/id", 1, 0, n);
  g.mass_kg = readDataset<double>(s, h, "mass", "/grains/mass", 1, 0, n);
  g.volume_m3 = readDataset<double>(s, h, "volume", "/grains/volume", 1, 0, n);
  g.bound_radius_m = readDataset<double>(s, h, "bound_radius", "/grains/bound_radius", 1, 0, n);
  g.radius_m = readDataset<double>(s, h, "radius", "/grains/radius", 1, 0, n);
  g.inertia_kg_m2 = readDataset<double>(s, h, "inertia", "/grains/inertia", 2, 3, n);
  if (g.shape != GrainShape::kSpheroPolyhedron) return;
  g.vertex_offset = readDataset<std::int64_t>(s, h, "vertex_offset", "/grains/vertex_offset", 1, 0, n + 1);
  g.vertices_m = readDataset<double>(s, h, "vertices", "/grains/vertices", 2, 3, -1);
  g.face_offset = readDataset<std::int64_t>(s, h, "face_offset", "/grains/face_offset", 1, 0, n + 1);
  g.face_vertex_offset =
      readDataset<std::int64_t>(s, h, "face_vertex_offset", "/grains/face_vertex_offset", 1, 0, -1);
  g.face_vertices = readDataset<std::int64_t>(s, h, "face_vertices", "/grains/face_vertices", 1, 0, -1);
}

void readSnapshots(Sink& s, hid_t root, long long n, GrainShape shape, std::vector<Snapshot>& out) {
  Hid grp = detail::openGroup(s, root, "snapshots", "/snapshots");
  if (!s.ok()) return;
  const std::int64_t count = readAttr<std::int64_t>(s, grp.get(), "count", "/snapshots");
  const std::vector<double> t = readDataset<double>(s, grp.get(), "t", "/snapshots/t", 1, 0, -1);
  if (!s.ok()) return;
  if (count < 0 || t.size() != static_cast<std::size_t>(count)) {
    return s.failPlain("/snapshots/t has " + std::to_string(t.size()) + " entries for count " +
                       std::to_string(count));
  }
  for (std::int64_t k = 0; k < count && s.ok(); ++k) {
    const std::string name = snapshotName(static_cast<std::size_t>(k));
    const std::string path = "/snapshots/" + name;
    Hid g = detail::openGroup(s, grp.get(), name, path);
    if (!s.ok()) return;
    Snapshot snap;
    snap.t_s = readAttr<double>(s, g.get(), "t_s", path);
    snap.x_m = readDataset<double>(s, g.get(), "x", path + "/x", 2, 3, n);
    snap.q = readDataset<double>(s, g.get(), "q", path + "/q", 2, 4, n);
    snap.v_m_s = readDataset<double>(s, g.get(), "v", path + "/v", 2, 3, n);
    snap.omega_1_s = readDataset<double>(s, g.get(), "omega", path + "/omega", 2, 3, n);
    if (shape == GrainShape::kSpheroPolyhedron) {
      snap.surface_points_m =
          readDataset<double>(s, g.get(), "surface_points", path + "/surface_points", 2, 3, -1);
    }
    out.push_back(std::move(snap));
  }
}

void readSeries(Sink& s, hid_t root, Series& ser) {
  Hid g = detail::openGroup(s, root, "series", "/series");
  if (!s.ok()) return;
  const hid_t h = g.get();
  hsize_t t = 0;
  ser.t_s = readDataset<double>(s, h, "t", "/series/t", 1, 0, -1, &t);
  const long long T = static_cast<long long>(t);
  ser.ke_trans_J = readDataset<double>(s, h, "ke_trans", "/series/ke_trans", 1, 0, T);
  ser.ke_rot_J = readDataset<double>(s, h, "ke_rot", "/series/ke_rot", 1, 0, T);
  ser.potential_J = readDataset<double>(s, h, "potential", "/series/potential", 1, 0, T);
  ser.elastic_J = readDataset<double>(s, h, "elastic", "/series/elastic", 1, 0, T);
  ser.dissipated_damping_J =
      readDataset<double>(s, h, "dissipated_damping", "/series/dissipated_damping", 1, 0, T);
  ser.dissipated_friction_J =
      readDataset<double>(s, h, "dissipated_friction", "/series/dissipated_friction", 1, 0, T);
  ser.dissipated_rolling_J =
      readDataset<double>(s, h, "dissipated_rolling", "/series/dissipated_rolling", 1, 0, T);
  ser.front_radius_m = readDataset<double>(s, h, "front_radius", "/series/front_radius", 1, 0, T);
  ser.active_contacts =
      readDataset<std::int64_t>(s, h, "active_contacts", "/series/active_contacts", 1, 0, T);
  if (readAttr<std::uint8_t>(s, h, "has_budget", "/series") != 0) {
    Series::Budget b;
    b.initial_J = readAttr<double>(s, h, "initial_J", "/series");
    b.released_J = readAttr<double>(s, h, "released_J", "/series");
    b.dissipated_J = readAttr<double>(s, h, "dissipated_J", "/series");
    b.max_residual_J = readAttr<double>(s, h, "max_residual_J", "/series");
    b.closure_rel = readAttr<double>(s, h, "closure_rel", "/series");
    b.damping_fraction = readAttr<double>(s, h, "damping_fraction", "/series");
    b.friction_fraction = readAttr<double>(s, h, "friction_fraction", "/series");
    b.rolling_fraction = readAttr<double>(s, h, "rolling_fraction", "/series");
    ser.budget = b;
  }
}

void readRunout(Sink& s, hid_t root, RunoutHistogram& r) {
  Hid g = detail::openGroup(s, root, "runout", "/runout");
  if (!s.ok()) return;
  hsize_t k = 0;
  r.r_m = readDataset<double>(s, g.get(), "r", "/runout/r", 1, 0, -1, &k);
  r.p_dm_1_m = readDataset<double>(s, g.get(), "P_dm", "/runout/P_dm", 1, 0, static_cast<long long>(k));
  r.count = readDataset<std::int64_t>(s, g.get(), "count", "/runout/count", 1, 0, static_cast<long long>(k));
  r.bin_width_m = readAttr<double>(s, g.get(), "bin_width_m", "/runout");
  r.threshold = readAttr<double>(s, g.get(), "threshold", "/runout");
  r.R_inf_m = readAttr<double>(s, g.get(), "R_inf_m", "/runout");
  r.R_i_m = readAttr<double>(s, g.get(), "R_i_m", "/runout");
  r.n_total = readAttr<std::int64_t>(s, g.get(), "n_total", "/runout");
}

void readProfile(Sink& s, hid_t root, DepositProfile& p) {
  Hid g = detail::openGroup(s, root, "profile", "/profile");
  if (!s.ok()) return;
  hsize_t k = 0;
  p.r_m = readDataset<double>(s, g.get(), "r", "/profile/r", 1, 0, -1, &k);
  p.h_m = readDataset<double>(s, g.get(), "h", "/profile/h", 1, 0, static_cast<long long>(k));
  p.count = readDataset<std::int64_t>(s, g.get(), "count", "/profile/count", 1, 0, static_cast<long long>(k));
  p.bin_width_m = readAttr<double>(s, g.get(), "bin_width_m", "/profile");
}

void readContacts(Sink& s, hid_t root, ContactSnapshot& c) {
  Hid g = detail::openGroup(s, root, "contacts", "/contacts");
  if (!s.ok()) return;
  hsize_t m = 0;
  c.t_s = readAttr<double>(s, g.get(), "t_s", "/contacts");
  c.i = readDataset<std::int64_t>(s, g.get(), "i", "/contacts/i", 1, 0, -1, &m);
  const long long M = static_cast<long long>(m);
  c.j = readDataset<std::int64_t>(s, g.get(), "j", "/contacts/j", 1, 0, M);
  c.point_m = readDataset<double>(s, g.get(), "point", "/contacts/point", 2, 3, M);
  c.force_N = readDataset<double>(s, g.get(), "force", "/contacts/force", 2, 3, M);
  c.overlap_m = readDataset<double>(s, g.get(), "overlap", "/contacts/overlap", 1, 0, M);
}

void readCorrelation(Sink& s, hid_t root, Correlation& c) {
  Hid g = detail::openGroup(s, root, "correlation", "/correlation");
  if (!s.ok()) return;
  const hid_t h = g.get();
  hsize_t k = 0;
  c.z_m = readDataset<double>(s, h, "z", "/correlation/z", 1, 0, -1, &k);
  c.g = readDataset<double>(s, h, "G", "/correlation/G", 1, 0, static_cast<long long>(k));
  c.pairs = readDataset<std::int64_t>(s, h, "pairs", "/correlation/pairs", 1, 0, static_cast<long long>(k));
  c.t_s = readAttr<double>(s, h, "t_s", "/correlation");
  c.dt_s = readAttr<double>(s, h, "dt_s", "/correlation");
  c.mean_abs_dz_m = readAttr<double>(s, h, "mean_abs_dz_m", "/correlation");
  c.A = readAttr<double>(s, h, "A", "/correlation");
  c.xi_m = readAttr<double>(s, h, "xi_m", "/correlation");
  c.H_t_m = readAttr<double>(s, h, "H_t_m", "/correlation");
  c.xi_over_H_t = readAttr<double>(s, h, "xi_over_H_t", "/correlation");
  c.fit_ok = readAttr<std::uint8_t>(s, h, "fit_ok", "/correlation") != 0;
}

void readForceNetwork(Sink& s, hid_t root, ForceNetwork& f) {
  Hid g = detail::openGroup(s, root, "force_network", "/force_network");
  if (!s.ok()) return;
  const hid_t h = g.get();
  const std::string p = "/force_network";
  f.t_s = readAttr<double>(s, h, "t_s", p);
  f.mean_force_N = readAttr<double>(s, h, "mean_force_N", p);
  f.n_links = readAttr<std::int64_t>(s, h, "n_links", p);
  f.n_walls = readAttr<std::int64_t>(s, h, "n_walls", p);
  f.n_strong = readAttr<std::int64_t>(s, h, "n_strong", p);
  f.h_s_m = readAttr<double>(s, h, "h_s_m", p);
  f.strong_top_m = readAttr<double>(s, h, "strong_top_m", p);
  f.H_t_m = readAttr<double>(s, h, "H_t_m", p);
  f.ok = readAttr<std::uint8_t>(s, h, "ok", p) != 0;
  f.message = readAttrString(s, h, "message", p);
  hsize_t l = 0, m = 0;
  f.layer_z_m = readDataset<double>(s, h, "layer_z", p + "/layer_z", 1, 0, -1, &l);
  f.layer_spanned =
      readDataset<std::uint8_t>(s, h, "layer_spanned", p + "/layer_spanned", 1, 0, static_cast<long long>(l));
  f.link_i = readDataset<std::int64_t>(s, h, "link_i", p + "/link_i", 1, 0, -1, &m);
  f.link_j = readDataset<std::int64_t>(s, h, "link_j", p + "/link_j", 1, 0, static_cast<long long>(m));
  f.link_force_N =
      readDataset<double>(s, h, "link_force", p + "/link_force", 1, 0, static_cast<long long>(m));
}

void readFloor(Sink& s, hid_t root, FixedLayer& f) {
  Hid g = detail::openGroup(s, root, "floor", "/floor");
  if (!s.ok()) return;
  const hid_t h = g.get();
  hsize_t n = 0;
  f.extent_m = readAttr<double>(s, h, "extent_m", "/floor");
  f.radius_m = readDataset<double>(s, h, "radius", "/floor/radius", 1, 0, -1, &n);
  f.x_m = readDataset<double>(s, h, "x", "/floor/x", 2, 3, static_cast<long long>(n));
}

}  // namespace

Result<ResultsFile> readResults(const std::string& path, const ReadOptions& options) {
  detail::QuietErrors quiet;
  Sink s;
  Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) {
    s.fail("cannot open " + path);
    return s.error();
  }
  const hid_t root = file.get();
  ResultsFile r;
  r.schema_version = readAttrString(s, root, "schema_version", "/");
  if (!s.ok()) return s.error();
  if (r.schema_version != kSchemaVersion) {  // one major version so far: its id must match exactly
    return Error{
        ErrorCode::kInvalidArgument,
        path + ": schema_version \"" + r.schema_version + "\"; this reader reads \"" + kSchemaVersion + "\"",
        ""};
  }
  readProvenance(s, root, r);
  std::int64_t n = 0;
  readGrainHeader(s, root, n, r.grains.shape);
  if (options.grains) readGrains(s, root, n, r.grains);
  if (options.snapshots) readSnapshots(s, root, n, r.grains.shape, r.snapshots);
  if (s.ok() && detail::hasChild(root, "series")) readSeries(s, root, r.series.emplace());
  if (s.ok() && detail::hasChild(root, "runout")) readRunout(s, root, r.runout.emplace());
  if (s.ok() && detail::hasChild(root, "profile")) readProfile(s, root, r.profile.emplace());
  if (s.ok() && options.contacts && detail::hasChild(root, "contacts"))
    readContacts(s, root, r.contacts.emplace());
  if (s.ok() && detail::hasChild(root, "correlation")) readCorrelation(s, root, r.correlation.emplace());
  if (s.ok() && detail::hasChild(root, "force_network")) readForceNetwork(s, root, r.force_network.emplace());
  if (s.ok() && detail::hasChild(root, "floor")) readFloor(s, root, r.floor.emplace());
  if (!s.ok()) {
    Error e = s.error();
    e.message = path + ": " + e.message;
    return e;
  }
  return r;
}

}  // namespace runout::h5io
