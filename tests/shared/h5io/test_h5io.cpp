// Tests of shared/h5io: the results file round trip (write, read back, every dataset and attribute
// compared exactly), the surface mesh of a known polyhedron, the XDMF index against the file, and the
// errors (bad input, missing file, another schema version, a dataset of the wrong shape).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "shared/h5io/results.h"
#include "shared/h5io/surface.h"
#include "shared/h5io/xdmf.h"

namespace runout::h5io {
namespace {

namespace fs = std::filesystem;

/// A folder of its own under the system temp dir, removed at the end.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("runout_h5io_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

using V3 = std::array<double, 3>;

/// Appends an axis-aligned cube core of half side a (8 vertices, 6 faces CCW from outside) to g.
void addCube(GrainTable& g, double a, double rs) {
  const std::int64_t base = static_cast<std::int64_t>(g.vertices_m.size() / 3);
  for (int k = 0; k < 8; ++k) {
    g.vertices_m.insert(g.vertices_m.end(), {(k & 1) ? a : -a, (k & 2) ? a : -a, (k & 4) ? a : -a});
  }
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      // The four vertices with bit `axis` == side, in a cycle over the other two bits.
      const int o1 = (axis + 1) % 3, o2 = (axis + 2) % 3;
      const int bits[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      std::array<std::int64_t, 4> ring{};
      for (int r = 0; r < 4; ++r) ring[r] = (side << axis) | (bits[r][0] << o1) | (bits[r][1] << o2);
      // (e1 x e2) along +axis for this cycle; the -axis face goes the other way round.
      if (side == 0) std::swap(ring[1], ring[3]);
      for (std::int64_t v : ring) g.face_vertices.push_back(base + v);
      g.face_vertex_offset.push_back(static_cast<std::int64_t>(g.face_vertices.size()));
    }
  }
  const std::size_t k = g.id.size();
  g.id.push_back(static_cast<std::int64_t>(k));
  const double side = 2 * a;
  g.mass_kg.push_back(2650.0 * side * side * side);
  g.volume_m3.push_back(side * side * side);
  g.bound_radius_m.push_back(std::sqrt(3.0) * a + rs);
  g.radius_m.push_back(rs);
  const double I = g.mass_kg.back() * side * side / 6.0;
  g.inertia_kg_m2.insert(g.inertia_kg_m2.end(), {I, I, I});
  g.vertex_offset.push_back(static_cast<std::int64_t>(g.vertices_m.size() / 3));
  g.face_offset.push_back(static_cast<std::int64_t>(g.face_vertex_offset.size() - 1));
}

GrainTable twoCubes() {
  GrainTable g;
  g.shape = GrainShape::kSpheroPolyhedron;
  g.vertex_offset = {0};
  g.face_offset = {0};
  g.face_vertex_offset = {0};
  addCube(g, 0.001, 0.0001);
  addCube(g, 0.0008, 0.0001);
  return g;
}

Snapshot snapshotOf(std::size_t n, double t, double angle) {
  Snapshot s;
  s.t_s = t;
  for (std::size_t k = 0; k < n; ++k) {
    s.x_m.insert(s.x_m.end(), {0.003 * k + t, -0.001 * k, 0.001 + 0.002 * k});
    // Rotation by `angle` about z.
    s.q.insert(s.q.end(), {std::cos(angle / 2), 0.0, 0.0, std::sin(angle / 2)});
    s.v_m_s.insert(s.v_m_s.end(), {0.1 * k, -0.2, 0.3 + t});
    s.omega_1_s.insert(s.omega_1_s.end(), {1.0, 2.0 * k, -3.0});
  }
  return s;
}

/// A file with every part filled.
ResultsFile fullFile(GrainTable grains) {
  ResultsFile r;
  Provenance& p = r.provenance;
  p.config_json = R"({"schema":"runout.column/1","seed":7})";
  // Larger than the 64 KiB an HDF5 object header can hold: variable-length strings live in the heap.
  p.summary_json = R"({"status":"at_rest","runout":1.5,"pad":")" + std::string(100000, 'x') + "\"}";
  p.runout_version = "0.1.0";
  p.engine_version = "0.1.0";
  p.seed = 18446744073709551615ULL;
  p.host = "h\xc3\xb6st";  // UTF-8 survives
  p.created_at = "2026-12-13T18:40:10Z";
  p.run_status = "at_rest";
  p.dt_s = 3.6e-6;
  p.end_time_s = 0.5;
  p.wall_s = 1.25;
  const std::size_t n = grains.size();
  r.grains = std::move(grains);
  r.snapshots = {snapshotOf(n, 0.0, 0.0), snapshotOf(n, 0.1, 0.7)};
  Series& s = r.series.emplace();
  for (int k = 0; k < 5; ++k) {
    s.t_s.push_back(0.005 * k);
    s.ke_trans_J.push_back(1e-3 * k);
    s.ke_rot_J.push_back(1e-4 * k);
    s.potential_J.push_back(1.0 - 0.01 * k);
    s.elastic_J.push_back(1e-5);
    s.dissipated_damping_J.push_back(2e-3 * k);
    s.dissipated_friction_J.push_back(3e-3 * k);
    s.dissipated_rolling_J.push_back(0.0);
    s.front_radius_m.push_back(0.01 + 0.001 * k);
    s.active_contacts.push_back(10 + k);
  }
  s.budget = Series::Budget{1.0, 0.04, 1e-6, 0.02, 5e-5, 0.4, 0.6, 0.0};
  RunoutHistogram& h = r.runout.emplace();
  h.r_m = {0.001, 0.003, 0.005};
  h.p_dm_1_m = {500.0, 166.0, 0.0};
  h.count = {1, 1, 0};
  h.bin_width_m = 0.002;
  h.threshold = 0.05;
  h.R_inf_m = 0.003;
  h.R_i_m = 0.004;
  h.n_total = 2;
  DepositProfile& pr = r.profile.emplace();
  pr.r_m = {0.001, 0.003};
  pr.h_m = {0.002, 0.0011};
  pr.count = {1, 1};
  pr.bin_width_m = 0.002;
  ContactSnapshot& c = r.contacts.emplace();
  c.t_s = 0.0;
  c.i = {0, 0, 1};
  c.j = {1, -1, -2};
  c.point_m = {0.0015, 0, 0.001, 0, 0, 0, 0.004, 0, 0.003};
  c.force_N = {0.1, 0, 0, 0, 0, 0.2, -0.05, 0, 0};
  c.overlap_m = {1e-6, 2e-6, 5e-7};
  Correlation& g = r.correlation.emplace();
  g.z_m = {0.002, 0.004};
  g.g = {0.8, 0.3};
  g.pairs = {12, 7};
  g.t_s = 0.05;
  g.dt_s = 3.6e-6;
  g.mean_abs_dz_m = 1e-7;
  g.A = 1.2;
  g.xi_m = 0.003;
  g.H_t_m = 0.02;
  g.xi_over_H_t = 0.15;
  g.fit_ok = true;
  ForceNetwork& f = r.force_network.emplace();
  f.t_s = 0.0;
  f.mean_force_N = 0.1;
  f.n_links = 1;
  f.n_walls = 2;
  f.n_strong = 0;
  f.h_s_m = 0.0;
  f.strong_top_m = 0.0;
  f.H_t_m = 0.004;
  f.ok = true;
  f.message = "";
  f.layer_z_m = {0.0, 0.002};
  f.layer_spanned = {0, 1};
  f.link_i = {0};
  f.link_j = {1};
  f.link_force_N = {0.1};
  return r;
}

void expectSame(const ResultsFile& a, const ResultsFile& b) {
  EXPECT_EQ(a.schema_version, b.schema_version);
  const Provenance &p = a.provenance, &q = b.provenance;
  EXPECT_EQ(p.config_json, q.config_json);
  EXPECT_EQ(p.summary_json, q.summary_json);
  EXPECT_EQ(p.runout_version, q.runout_version);
  EXPECT_EQ(p.engine_version, q.engine_version);
  EXPECT_EQ(p.seed, q.seed);
  EXPECT_EQ(p.host, q.host);
  EXPECT_EQ(p.created_at, q.created_at);
  EXPECT_EQ(p.run_status, q.run_status);
  EXPECT_EQ(p.dt_s, q.dt_s);
  EXPECT_EQ(p.end_time_s, q.end_time_s);
  EXPECT_EQ(p.wall_s, q.wall_s);
  const GrainTable &g = a.grains, &h = b.grains;
  EXPECT_EQ(g.shape, h.shape);
  EXPECT_EQ(g.id, h.id);
  EXPECT_EQ(g.mass_kg, h.mass_kg);
  EXPECT_EQ(g.volume_m3, h.volume_m3);
  EXPECT_EQ(g.bound_radius_m, h.bound_radius_m);
  EXPECT_EQ(g.radius_m, h.radius_m);
  EXPECT_EQ(g.inertia_kg_m2, h.inertia_kg_m2);
  EXPECT_EQ(g.vertex_offset, h.vertex_offset);
  EXPECT_EQ(g.vertices_m, h.vertices_m);
  EXPECT_EQ(g.face_offset, h.face_offset);
  EXPECT_EQ(g.face_vertex_offset, h.face_vertex_offset);
  EXPECT_EQ(g.face_vertices, h.face_vertices);
  ASSERT_EQ(a.snapshots.size(), b.snapshots.size());
  for (std::size_t k = 0; k < a.snapshots.size(); ++k) {
    EXPECT_EQ(a.snapshots[k].t_s, b.snapshots[k].t_s);
    EXPECT_EQ(a.snapshots[k].x_m, b.snapshots[k].x_m);
    EXPECT_EQ(a.snapshots[k].q, b.snapshots[k].q);
    EXPECT_EQ(a.snapshots[k].v_m_s, b.snapshots[k].v_m_s);
    EXPECT_EQ(a.snapshots[k].omega_1_s, b.snapshots[k].omega_1_s);
  }
  ASSERT_EQ(a.series.has_value(), b.series.has_value());
  if (a.series) {
    const Series &s = *a.series, &t = *b.series;
    EXPECT_EQ(s.t_s, t.t_s);
    EXPECT_EQ(s.ke_trans_J, t.ke_trans_J);
    EXPECT_EQ(s.ke_rot_J, t.ke_rot_J);
    EXPECT_EQ(s.potential_J, t.potential_J);
    EXPECT_EQ(s.elastic_J, t.elastic_J);
    EXPECT_EQ(s.dissipated_damping_J, t.dissipated_damping_J);
    EXPECT_EQ(s.dissipated_friction_J, t.dissipated_friction_J);
    EXPECT_EQ(s.dissipated_rolling_J, t.dissipated_rolling_J);
    EXPECT_EQ(s.front_radius_m, t.front_radius_m);
    EXPECT_EQ(s.active_contacts, t.active_contacts);
    ASSERT_EQ(s.budget.has_value(), t.budget.has_value());
    if (s.budget) {
      EXPECT_EQ(s.budget->initial_J, t.budget->initial_J);
      EXPECT_EQ(s.budget->released_J, t.budget->released_J);
      EXPECT_EQ(s.budget->max_residual_J, t.budget->max_residual_J);
      EXPECT_EQ(s.budget->dissipated_J, t.budget->dissipated_J);
      EXPECT_EQ(s.budget->closure_rel, t.budget->closure_rel);
      EXPECT_EQ(s.budget->damping_fraction, t.budget->damping_fraction);
      EXPECT_EQ(s.budget->friction_fraction, t.budget->friction_fraction);
      EXPECT_EQ(s.budget->rolling_fraction, t.budget->rolling_fraction);
    }
  }
  ASSERT_EQ(a.runout.has_value(), b.runout.has_value());
  if (a.runout) {
    EXPECT_EQ(a.runout->r_m, b.runout->r_m);
    EXPECT_EQ(a.runout->p_dm_1_m, b.runout->p_dm_1_m);
    EXPECT_EQ(a.runout->count, b.runout->count);
    EXPECT_EQ(a.runout->bin_width_m, b.runout->bin_width_m);
    EXPECT_EQ(a.runout->threshold, b.runout->threshold);
    EXPECT_EQ(a.runout->R_inf_m, b.runout->R_inf_m);
    EXPECT_EQ(a.runout->R_i_m, b.runout->R_i_m);
    EXPECT_EQ(a.runout->n_total, b.runout->n_total);
  }
  ASSERT_EQ(a.profile.has_value(), b.profile.has_value());
  if (a.profile) {
    EXPECT_EQ(a.profile->r_m, b.profile->r_m);
    EXPECT_EQ(a.profile->h_m, b.profile->h_m);
    EXPECT_EQ(a.profile->count, b.profile->count);
    EXPECT_EQ(a.profile->bin_width_m, b.profile->bin_width_m);
  }
  ASSERT_EQ(a.contacts.has_value(), b.contacts.has_value());
  if (a.contacts) {
    EXPECT_EQ(a.contacts->t_s, b.contacts->t_s);
    EXPECT_EQ(a.contacts->i, b.contacts->i);
    EXPECT_EQ(a.contacts->j, b.contacts->j);
    EXPECT_EQ(a.contacts->point_m, b.contacts->point_m);
    EXPECT_EQ(a.contacts->force_N, b.contacts->force_N);
    EXPECT_EQ(a.contacts->overlap_m, b.contacts->overlap_m);
  }
  ASSERT_EQ(a.correlation.has_value(), b.correlation.has_value());
  if (a.correlation) {
    const Correlation &c = *a.correlation, &d = *b.correlation;
    EXPECT_EQ(c.z_m, d.z_m);
    EXPECT_EQ(c.g, d.g);
    EXPECT_EQ(c.pairs, d.pairs);
    EXPECT_EQ(c.t_s, d.t_s);
    EXPECT_EQ(c.dt_s, d.dt_s);
    EXPECT_EQ(c.mean_abs_dz_m, d.mean_abs_dz_m);
    EXPECT_EQ(c.A, d.A);
    EXPECT_EQ(c.xi_m, d.xi_m);
    EXPECT_EQ(c.H_t_m, d.H_t_m);
    EXPECT_EQ(c.xi_over_H_t, d.xi_over_H_t);
    EXPECT_EQ(c.fit_ok, d.fit_ok);
  }
  ASSERT_EQ(a.force_network.has_value(), b.force_network.has_value());
  if (a.force_network) {
    const ForceNetwork &f = *a.force_network, &e = *b.force_network;
    EXPECT_EQ(f.t_s, e.t_s);
    EXPECT_EQ(f.mean_force_N, e.mean_force_N);
    EXPECT_EQ(f.n_links, e.n_links);
    EXPECT_EQ(f.n_walls, e.n_walls);
    EXPECT_EQ(f.n_strong, e.n_strong);
    EXPECT_EQ(f.h_s_m, e.h_s_m);
    EXPECT_EQ(f.strong_top_m, e.strong_top_m);
    EXPECT_EQ(f.H_t_m, e.H_t_m);
    EXPECT_EQ(f.ok, e.ok);
    EXPECT_EQ(f.message, e.message);
    EXPECT_EQ(f.layer_z_m, e.layer_z_m);
    EXPECT_EQ(f.layer_spanned, e.layer_spanned);
    EXPECT_EQ(f.link_i, e.link_i);
    EXPECT_EQ(f.link_j, e.link_j);
    EXPECT_EQ(f.link_force_N, e.link_force_N);
  }
}

TEST(H5ioRoundTrip, PolyhedraEveryDatasetAndAttribute) {
  TempDir dir;
  const ResultsFile r = fullFile(twoCubes());
  const std::string path = dir.file("results.h5");
  Result<bool> w = writeResults(path, r);
  ASSERT_TRUE(w.ok()) << w.error().describe();
  // No temporary file is left behind.
  for (const auto& e : fs::directory_iterator(dir.path())) EXPECT_EQ(e.path().filename(), "results.h5");
  Result<ResultsFile> back = readResults(path);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  expectSame(r, *back);
  // The surface points read back are the world-frame mesh of each snapshot.
  const SurfaceTopology topo = surfaceTopology(r.grains);
  ASSERT_EQ(back->snapshots.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_EQ(back->snapshots[k].surface_points_m, surfacePoints(topo, r.snapshots[k]));
}

TEST(H5ioRoundTrip, SpheresWithoutOptionalParts) {
  TempDir dir;
  ResultsFile r;
  r.grains.shape = GrainShape::kSphere;
  for (int k = 0; k < 3; ++k) {
    r.grains.id.push_back(k);
    r.grains.mass_kg.push_back(1e-5 * (k + 1));
    r.grains.volume_m3.push_back(4e-9);
    r.grains.bound_radius_m.push_back(0.001);
    r.grains.radius_m.push_back(0.001);
    r.grains.inertia_kg_m2.insert(r.grains.inertia_kg_m2.end(), {1e-12, 1e-12, 1e-12});
  }
  r.snapshots = {snapshotOf(3, 0.25, 0.0)};
  const std::string path = dir.file("results.h5");
  ASSERT_TRUE(writeResults(path, r).ok());
  Result<ResultsFile> back = readResults(path);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  expectSame(r, *back);
  EXPECT_TRUE(back->snapshots[0].surface_points_m.empty());
  EXPECT_FALSE(back->series || back->runout || back->profile || back->contacts || back->correlation ||
               back->force_network || back->floor);

  // A rough floor's fixed layer: written once, read back bit for bit, indexed in the XDMF as a static grid.
  FixedLayer& fl = r.floor.emplace();
  fl.x_m = {0.0, 0.0, -0.001, 0.002, 0.0, -0.001};
  fl.radius_m = {0.001, 0.001};
  fl.extent_m = 0.0025;
  ASSERT_TRUE(writeResults(path, r).ok());
  Result<ResultsFile> with_floor = readResults(path);
  ASSERT_TRUE(with_floor.ok()) << with_floor.error().describe();
  ASSERT_TRUE(with_floor->floor.has_value());
  EXPECT_EQ(with_floor->floor->x_m, fl.x_m);
  EXPECT_EQ(with_floor->floor->radius_m, fl.radius_m);
  EXPECT_EQ(with_floor->floor->extent_m, fl.extent_m);
  const std::string x = xdmfText(r, "results.h5");
  EXPECT_NE(x.find("<Grid Name=\"floor\" GridType=\"Uniform\">"), std::string::npos) << x;
  EXPECT_NE(x.find("TopologyType=\"Polyvertex\" NumberOfElements=\"2\""), std::string::npos) << x;
  EXPECT_NE(x.find("results.h5:/floor/radius"), std::string::npos) << x;
  fl.radius_m.pop_back();  // a length that disagrees is refused, naming the field
  const Result<bool> bad = writeResults(path, r);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("floor"), std::string::npos) << bad.error().message;
  r.floor.reset();

  // Skipping the bulky parts leaves them empty and still reads the rest.
  ReadOptions light;
  light.grains = false;
  light.snapshots = false;
  Result<ResultsFile> small = readResults(path, light);
  ASSERT_TRUE(small.ok()) << small.error().describe();
  EXPECT_TRUE(small->snapshots.empty());
  EXPECT_TRUE(small->grains.id.empty());
  EXPECT_EQ(small->provenance.seed, r.provenance.seed);
}

TEST(H5ioRoundTrip, WritingTwiceReplacesTheFile) {
  TempDir dir;
  const std::string path = dir.file("results.h5");
  ResultsFile r = fullFile(twoCubes());
  ASSERT_TRUE(writeResults(path, r).ok());
  r.provenance.run_status = "time_limit";
  r.series.reset();
  ASSERT_TRUE(writeResults(path, r).ok());
  Result<ResultsFile> back = readResults(path);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->provenance.run_status, "time_limit");
  EXPECT_FALSE(back->series.has_value());
}

TEST(H5ioSurface, CubeCoreGrowsBySpheroRadiusOnEveryFace) {
  const GrainTable g = twoCubes();
  const SurfaceTopology t = surfaceTopology(g);
  ASSERT_EQ(t.point_grain.size(), 16u);
  ASSERT_EQ(t.triangleCount(), 24u);  // 6 quads, 2 triangles each, per cube
  const double expect[2] = {0.001 + 0.0001, 0.0008 + 0.0001};
  for (std::size_t v = 0; v < 16; ++v) {
    const std::size_t k = v / 8;
    EXPECT_EQ(t.point_grain[v], static_cast<std::int64_t>(k));
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::abs(t.points_body_m[3 * v + a]), expect[k], 1e-15) << v;
  }
  // Every triangle faces outward: its normal points away from the grain centre.
  for (std::size_t f = 0; f < t.triangleCount(); ++f) {
    V3 p[3];
    for (int c = 0; c < 3; ++c) {
      const std::int64_t v = t.triangles[3 * f + c];
      p[c] = {t.points_body_m[3 * v], t.points_body_m[3 * v + 1], t.points_body_m[3 * v + 2]};
    }
    const V3 e1{p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
    const V3 e2{p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
    const V3 n{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    EXPECT_GT(n[0] * p[0][0] + n[1] * p[0][1] + n[2] * p[0][2], 0.0) << "triangle " << f;
    EXPECT_EQ(t.triangle_grain[f], t.point_grain[t.triangles[3 * f]]);
  }
  // World frame: a quarter turn about z maps body (x, y, z) to (-y, x, z), then the centre is added.
  Snapshot s = snapshotOf(2, 0.0, M_PI / 2);
  const std::vector<double> w = surfacePoints(t, s);
  for (std::size_t v = 0; v < 16; ++v) {
    const std::size_t k = v / 8;
    EXPECT_NEAR(w[3 * v], s.x_m[3 * k] - t.points_body_m[3 * v + 1], 1e-15);
    EXPECT_NEAR(w[3 * v + 1], s.x_m[3 * k + 1] + t.points_body_m[3 * v], 1e-15);
    EXPECT_NEAR(w[3 * v + 2], s.x_m[3 * k + 2] + t.points_body_m[3 * v + 2], 1e-15);
  }
}

TEST(H5ioXdmf, IndexesEverySnapshotInBothGrids) {
  const ResultsFile r = fullFile(twoCubes());
  const std::string x = xdmfText(r, "results.h5");
  // Two temporal collections (grains, surfaces), one grid each per snapshot, at the snapshot times.
  EXPECT_NE(x.find("<Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">"),
            std::string::npos);
  EXPECT_NE(x.find("<Grid Name=\"surfaces\" GridType=\"Collection\" CollectionType=\"Temporal\">"),
            std::string::npos);
  EXPECT_NE(x.find("<Time Value=\"0.10000000000000001\"/>"), std::string::npos);
  EXPECT_NE(x.find("TopologyType=\"Polyvertex\" NumberOfElements=\"2\""), std::string::npos);
  EXPECT_NE(x.find("TopologyType=\"Triangle\" NumberOfElements=\"24\""), std::string::npos);
  EXPECT_NE(x.find("results.h5:/snapshots/0001/surface_points"), std::string::npos);
  // Spheres: no surfaces grid, radius from /grains/radius.
  ResultsFile s = r;
  s.grains.shape = GrainShape::kSphere;
  const std::string xs = xdmfText(s, "results.h5");
  EXPECT_EQ(xs.find("surfaces"), std::string::npos);
  EXPECT_NE(xs.find("results.h5:/grains/radius"), std::string::npos);

  TempDir dir;
  ASSERT_TRUE(writeXdmf(dir.file("results.xdmf"), r, "results.h5").ok());
  std::ifstream in(dir.file("results.xdmf"));
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), x);
}

TEST(H5ioErrors, BadInputIsRefusedBeforeAnyFileIsMade) {
  TempDir dir;
  const std::string path = dir.file("results.h5");
  ResultsFile r = fullFile(twoCubes());
  r.snapshots[1].v_m_s.pop_back();
  Result<bool> w = writeResults(path, r);
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(w.error().message.find("v_m_s"), std::string::npos) << w.error().message;
  EXPECT_FALSE(fs::exists(path));

  r = fullFile(twoCubes());
  r.grains.face_vertices[0] = 9;  // a vertex of the other cube
  w = writeResults(path, r);
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("another grain"), std::string::npos) << w.error().message;

  r = fullFile(twoCubes());
  r.series->active_contacts.push_back(1);
  EXPECT_FALSE(writeResults(path, r).ok());
}

TEST(H5ioErrors, UnwritableFolderAndMissingFile) {
  Result<bool> w = writeResults("/nonexistent-folder/results.h5", fullFile(twoCubes()));
  ASSERT_FALSE(w.ok());
  EXPECT_EQ(w.error().code, ErrorCode::kIo);
  EXPECT_NE(w.error().message.find("HDF5"), std::string::npos) << w.error().message;
  Result<ResultsFile> r = readResults("/nonexistent-folder/results.h5");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  TempDir dir;
  std::ofstream(dir.file("not.h5")) << "plain text";
  r = readResults(dir.file("not.h5"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
}

/// Rewrites one string attribute of the root or one dataset, with the plain C API.
void replaceRootAttr(const std::string& path, const char* name, const char* value) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Adelete(f, name), 0);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(H5Awrite(a, t, &value), 0);
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
  H5Fclose(f);
}

TEST(H5ioErrors, AnotherSchemaVersionOrAWrongShapeIsRefused) {
  TempDir dir;
  const std::string path = dir.file("results.h5");
  ASSERT_TRUE(writeResults(path, fullFile(twoCubes())).ok());
  replaceRootAttr(path, "schema_version", "runout.results/2");
  Result<ResultsFile> r = readResults(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_NE(r.error().message.find("runout.results/2"), std::string::npos) << r.error().message;

  // /series/ke_rot one sample short.
  ASSERT_TRUE(writeResults(path, fullFile(twoCubes())).ok());
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Ldelete(f, "/series/ke_rot", H5P_DEFAULT), 0);
  const hsize_t dims[1] = {4};
  hid_t s = H5Screate_simple(1, dims, nullptr);
  hid_t d = H5Dcreate2(f, "/series/ke_rot", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const double zeros[4] = {0, 0, 0, 0};
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros), 0);
  H5Dclose(d);
  H5Sclose(s);
  H5Fclose(f);
  r = readResults(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/series/ke_rot has 4 rows, expected 5"), std::string::npos)
      << r.error().message;
}

}  // namespace
}  // namespace runout::h5io
