// Writing results.h5 (docs/results-format.md). The file is built under a temporary name, closed,
// fsynced and renamed, so a reader sees either no file or a whole one.
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "hdf5_io.h"
#include "shared/h5io/results.h"
#include "shared/h5io/surface.h"

namespace runout::h5io {

using detail::Hid;
using detail::Sink;
using detail::writeAttr;
using detail::writeDataset;

std::string snapshotName(std::size_t k) {
  std::string digits = std::to_string(k);
  return digits.size() < 4 ? std::string(4 - digits.size(), '0') + digits : digits;
}

const char* grainShapeName(GrainShape shape) {
  return shape == GrainShape::kSphere ? "sphere" : "sphero_polyhedron";
}

namespace {

/// Error for an array whose length does not match its count.
Error badLength(const std::string& field, std::size_t got, std::size_t want) {
  return Error{ErrorCode::kInvalidArgument,
               field + " has " + std::to_string(got) + " values, expected " + std::to_string(want), ""};
}

#define RUNOUT_H5_CHECK_LEN(field, want)                                            \
  do {                                                                              \
    if ((field).size() != (want)) return badLength(#field, (field).size(), (want)); \
  } while (false)

/// Offsets that start at 0, never decrease and end at `total`.
bool goodOffsets(const std::vector<std::int64_t>& off, std::size_t total) {
  if (off.empty() || off.front() != 0 || static_cast<std::size_t>(off.back()) != total) return false;
  for (std::size_t k = 1; k < off.size(); ++k)
    if (off[k] < off[k - 1]) return false;
  return true;
}

using Dims = std::vector<hsize_t>;
hsize_t rows(std::size_t n) { return static_cast<hsize_t>(n); }

void writeProvenance(Sink& s, hid_t root, const ResultsFile& r) {
  const Provenance& p = r.provenance;
  writeAttr(s, root, "schema_version", kSchemaVersion);
  writeAttr(s, root, "config_json", p.config_json);
  writeAttr(s, root, "summary_json", p.summary_json);
  writeAttr(s, root, "runout_version", p.runout_version);
  writeAttr(s, root, "engine_version", p.engine_version);
  writeAttr(s, root, "seed", p.seed);
  writeAttr(s, root, "host", p.host);
  writeAttr(s, root, "created_at", p.created_at);
  writeAttr(s, root, "run_status", p.run_status);
  writeAttr(s, root, "dt_s", p.dt_s);
  writeAttr(s, root, "end_time_s", p.end_time_s);
  writeAttr(s, root, "wall_s", p.wall_s);
  writeAttr(s, root, "n_grains", static_cast<std::int64_t>(r.grains.size()));
  writeAttr(s, root, "grain_shape", grainShapeName(r.grains.shape));
  writeAttr(s, root, "units", "SI");
}

void writeGrains(Sink& s, hid_t root, const GrainTable& g, const SurfaceTopology& surf) {
  Hid grp = detail::createGroup(s, root, "grains", "/grains");
  if (!s.ok()) return;
  const hid_t h = grp.get();
  const hsize_t n = rows(g.size());
  writeAttr(s, h, "shape", grainShapeName(g.shape));
  writeAttr(s, h, "count", static_cast<std::int64_t>(g.size()));
  writeDataset(s, h, "id", g.id, Dims{n}, false, "1");
  writeDataset(s, h, "mass", g.mass_kg, Dims{n}, false, "kg");
  writeDataset(s, h, "volume", g.volume_m3, Dims{n}, false, "m^3");
  writeDataset(s, h, "bound_radius", g.bound_radius_m, Dims{n}, false, "m");
  writeDataset(s, h, "radius", g.radius_m, Dims{n}, false, "m");
  writeDataset(s, h, "inertia", g.inertia_kg_m2, Dims{n, 3}, false, "kg m^2");
  if (g.shape != GrainShape::kSpheroPolyhedron) return;
  const hsize_t nv = rows(g.vertices_m.size() / 3);
  writeDataset(s, h, "vertex_offset", g.vertex_offset, Dims{n + 1}, false, "1");
  writeDataset(s, h, "vertices", g.vertices_m, Dims{nv, 3}, true, "m");
  writeDataset(s, h, "face_offset", g.face_offset, Dims{n + 1}, false, "1");
  writeDataset(s, h, "face_vertex_offset", g.face_vertex_offset, Dims{rows(g.face_vertex_offset.size())},
               true, "1");
  writeDataset(s, h, "face_vertices", g.face_vertices, Dims{rows(g.face_vertices.size())}, true, "1");
  writeDataset(s, h, "surface_points_body", surf.points_body_m, Dims{nv, 3}, true, "m");
  writeDataset(s, h, "surface_point_grain", surf.point_grain, Dims{nv}, true, "1");
  writeDataset(s, h, "surface_triangles", surf.triangles, Dims{rows(surf.triangleCount()), 3}, true, "1");
  writeDataset(s, h, "surface_triangle_grain", surf.triangle_grain, Dims{rows(surf.triangleCount())}, true,
               "1");
  s.check(grp.close(), "close group /grains");
}

void writeSnapshots(Sink& s, hid_t root, const ResultsFile& r, const SurfaceTopology& surf) {
  Hid grp = detail::createGroup(s, root, "snapshots", "/snapshots");
  if (!s.ok()) return;
  writeAttr(s, grp.get(), "count", static_cast<std::int64_t>(r.snapshots.size()));
  std::vector<double> times;
  for (const Snapshot& snap : r.snapshots) times.push_back(snap.t_s);
  writeDataset(s, grp.get(), "t", times, Dims{rows(times.size())}, false, "s");
  const hsize_t n = rows(r.grains.size());
  for (std::size_t k = 0; k < r.snapshots.size() && s.ok(); ++k) {
    const Snapshot& snap = r.snapshots[k];
    const std::string name = snapshotName(k);
    Hid g = detail::createGroup(s, grp.get(), name, "/snapshots/" + name);
    if (!s.ok()) return;
    writeAttr(s, g.get(), "t_s", snap.t_s);
    writeDataset(s, g.get(), "x", snap.x_m, Dims{n, 3}, true, "m");
    writeDataset(s, g.get(), "q", snap.q, Dims{n, 4}, true, "1");
    writeDataset(s, g.get(), "v", snap.v_m_s, Dims{n, 3}, true, "m/s");
    writeDataset(s, g.get(), "omega", snap.omega_1_s, Dims{n, 3}, true, "1/s");
    if (r.grains.shape == GrainShape::kSpheroPolyhedron) {
      const std::vector<double> pts = surfacePoints(surf, snap);
      writeDataset(s, g.get(), "surface_points", pts, Dims{rows(pts.size() / 3), 3}, true, "m");
    }
    s.check(g.close(), "close group /snapshots/" + name);
  }
  s.check(grp.close(), "close group /snapshots");
}

void writeSeries(Sink& s, hid_t root, const Series& ser) {
  Hid g = detail::createGroup(s, root, "series", "/series");
  if (!s.ok()) return;
  const Dims d{rows(ser.size())};
  const hid_t h = g.get();
  writeAttr(s, h, "count", static_cast<std::int64_t>(ser.size()));
  writeDataset(s, h, "t", ser.t_s, d, true, "s");
  writeDataset(s, h, "ke_trans", ser.ke_trans_J, d, true, "J");
  writeDataset(s, h, "ke_rot", ser.ke_rot_J, d, true, "J");
  writeDataset(s, h, "potential", ser.potential_J, d, true, "J");
  writeDataset(s, h, "elastic", ser.elastic_J, d, true, "J");
  writeDataset(s, h, "dissipated_damping", ser.dissipated_damping_J, d, true, "J");
  writeDataset(s, h, "dissipated_friction", ser.dissipated_friction_J, d, true, "J");
  writeDataset(s, h, "dissipated_rolling", ser.dissipated_rolling_J, d, true, "J");
  writeDataset(s, h, "front_radius", ser.front_radius_m, d, true, "m");
  writeDataset(s, h, "active_contacts", ser.active_contacts, d, true, "1");
  writeAttr(s, h, "has_budget", static_cast<std::uint8_t>(ser.budget ? 1 : 0));
  if (ser.budget) {
    const Series::Budget& b = *ser.budget;
    writeAttr(s, h, "initial_J", b.initial_J);
    writeAttr(s, h, "released_J", b.released_J);
    writeAttr(s, h, "dissipated_J", b.dissipated_J);
    writeAttr(s, h, "max_residual_J", b.max_residual_J);
    writeAttr(s, h, "closure_rel", b.closure_rel);
    writeAttr(s, h, "damping_fraction", b.damping_fraction);
    writeAttr(s, h, "friction_fraction", b.friction_fraction);
    writeAttr(s, h, "rolling_fraction", b.rolling_fraction);
  }
  s.check(g.close(), "close group /series");
}

void writeRunout(Sink& s, hid_t root, const RunoutHistogram& r) {
  Hid g = detail::createGroup(s, root, "runout", "/runout");
  if (!s.ok()) return;
  const Dims d{rows(r.r_m.size())};
  writeDataset(s, g.get(), "r", r.r_m, d, false, "m");
  writeDataset(s, g.get(), "P_dm", r.p_dm_1_m, d, false, "1/m");
  writeDataset(s, g.get(), "count", r.count, d, false, "1");
  writeAttr(s, g.get(), "bin_width_m", r.bin_width_m);
  writeAttr(s, g.get(), "threshold", r.threshold);
  writeAttr(s, g.get(), "R_inf_m", r.R_inf_m);
  writeAttr(s, g.get(), "R_i_m", r.R_i_m);
  writeAttr(s, g.get(), "n_total", r.n_total);
  s.check(g.close(), "close group /runout");
}

void writeProfile(Sink& s, hid_t root, const DepositProfile& p) {
  Hid g = detail::createGroup(s, root, "profile", "/profile");
  if (!s.ok()) return;
  const Dims d{rows(p.r_m.size())};
  writeDataset(s, g.get(), "r", p.r_m, d, false, "m");
  writeDataset(s, g.get(), "h", p.h_m, d, false, "m");
  writeDataset(s, g.get(), "count", p.count, d, false, "1");
  writeAttr(s, g.get(), "bin_width_m", p.bin_width_m);
  s.check(g.close(), "close group /profile");
}

void writeContacts(Sink& s, hid_t root, const ContactSnapshot& c) {
  Hid g = detail::createGroup(s, root, "contacts", "/contacts");
  if (!s.ok()) return;
  const hsize_t m = rows(c.i.size());
  writeAttr(s, g.get(), "t_s", c.t_s);
  writeAttr(s, g.get(), "count", static_cast<std::int64_t>(c.i.size()));
  writeDataset(s, g.get(), "i", c.i, Dims{m}, true, "1");
  writeDataset(s, g.get(), "j", c.j, Dims{m}, true, "1");
  writeDataset(s, g.get(), "point", c.point_m, Dims{m, 3}, true, "m");
  writeDataset(s, g.get(), "force", c.force_N, Dims{m, 3}, true, "N");
  writeDataset(s, g.get(), "overlap", c.overlap_m, Dims{m}, true, "m");
  s.check(g.close(), "close group /contacts");
}

void writeCorrelation(Sink& s, hid_t root, const Correlation& c) {
  Hid g = detail::createGroup(s, root, "correlation", "/correlation");
  if (!s.ok()) return;
  const Dims d{rows(c.z_m.size())};
  const hid_t h = g.get();
  writeDataset(s, h, "z", c.z_m, d, false, "m");
  writeDataset(s, h, "G", c.g, d, false, "1");
  writeDataset(s, h, "pairs", c.pairs, d, false, "1");
  writeAttr(s, h, "t_s", c.t_s);
  writeAttr(s, h, "dt_s", c.dt_s);
  writeAttr(s, h, "mean_abs_dz_m", c.mean_abs_dz_m);
  writeAttr(s, h, "A", c.A);
  writeAttr(s, h, "xi_m", c.xi_m);
  writeAttr(s, h, "H_t_m", c.H_t_m);
  writeAttr(s, h, "xi_over_H_t", c.xi_over_H_t);
  writeAttr(s, h, "fit_ok", static_cast<std::uint8_t>(c.fit_ok ? 1 : 0));
  s.check(g.close(), "close group /correlation");
}

void writeForceNetwork(Sink& s, hid_t root, const ForceNetwork& f) {
  Hid g = detail::createGroup(s, root, "force_network", "/force_network");
  if (!s.ok()) return;
  const hid_t h = g.get();
  writeAttr(s, h, "t_s", f.t_s);
  writeAttr(s, h, "mean_force_N", f.mean_force_N);
  writeAttr(s, h, "n_links", f.n_links);
  writeAttr(s, h, "n_walls", f.n_walls);
  writeAttr(s, h, "n_strong", f.n_strong);
  writeAttr(s, h, "h_s_m", f.h_s_m);
  writeAttr(s, h, "strong_top_m", f.strong_top_m);
  writeAttr(s, h, "H_t_m", f.H_t_m);
  writeAttr(s, h, "ok", static_cast<std::uint8_t>(f.ok ? 1 : 0));
  writeAttr(s, h, "message", f.message);
  writeDataset(s, h, "layer_z", f.layer_z_m, Dims{rows(f.layer_z_m.size())}, false, "m");
  writeDataset(s, h, "layer_spanned", f.layer_spanned, Dims{rows(f.layer_spanned.size())}, false, "1");
  const Dims p{rows(f.link_i.size())};
  writeDataset(s, h, "link_i", f.link_i, p, true, "1");
  writeDataset(s, h, "link_j", f.link_j, p, true, "1");
  writeDataset(s, h, "link_force", f.link_force_N, p, true, "N");
  s.check(g.close(), "close group /force_network");
}

void writeFloor(Sink& s, hid_t root, const FixedLayer& f) {
  Hid g = detail::createGroup(s, root, "floor", "/floor");
  if (!s.ok()) return;
  const hid_t h = g.get();
  writeAttr(s, h, "kind", "rough");
  writeAttr(s, h, "count", static_cast<std::int64_t>(f.size()));
  writeAttr(s, h, "extent_m", f.extent_m);
  writeDataset(s, h, "x", f.x_m, Dims{rows(f.size()), 3}, true, "m");
  writeDataset(s, h, "radius", f.radius_m, Dims{rows(f.size())}, true, "m");
  s.check(g.close(), "close group /floor");
}

Result<bool> fsyncPath(const std::string& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) return Error{ErrorCode::kIo, "cannot open " + path + " to sync it", ""};
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return Error{ErrorCode::kIo, "cannot sync " + path, ""};
  return true;
}

}  // namespace

Result<bool> validateResults(const ResultsFile& r) {
  const GrainTable& g = r.grains;
  const std::size_t n = g.size();
  RUNOUT_H5_CHECK_LEN(g.mass_kg, n);
  RUNOUT_H5_CHECK_LEN(g.volume_m3, n);
  RUNOUT_H5_CHECK_LEN(g.bound_radius_m, n);
  RUNOUT_H5_CHECK_LEN(g.radius_m, n);
  RUNOUT_H5_CHECK_LEN(g.inertia_kg_m2, 3 * n);
  for (std::size_t k = 0; k < n; ++k) {
    if (g.id[k] != static_cast<std::int64_t>(k)) {
      return Error{ErrorCode::kInvalidArgument,
                   "grains.id[" + std::to_string(k) + "] is not " + std::to_string(k), ""};
    }
  }
  if (g.shape == GrainShape::kSpheroPolyhedron) {
    if (g.vertices_m.size() % 3 != 0)
      return badLength("grains.vertices_m", g.vertices_m.size(), g.vertices_m.size() / 3 * 3);
    RUNOUT_H5_CHECK_LEN(g.vertex_offset, n + 1);
    RUNOUT_H5_CHECK_LEN(g.face_offset, n + 1);
    const std::size_t nv = g.vertices_m.size() / 3;
    if (!goodOffsets(g.vertex_offset, nv) || g.face_vertex_offset.empty() ||
        !goodOffsets(g.face_offset, g.face_vertex_offset.size() - 1) ||
        !goodOffsets(g.face_vertex_offset, g.face_vertices.size())) {
      return Error{ErrorCode::kInvalidArgument, "grains: inconsistent vertex or face offsets", ""};
    }
    for (std::size_t k = 0; k < n; ++k) {
      for (std::int64_t f = g.face_offset[k]; f < g.face_offset[k + 1]; ++f) {
        if (g.face_vertex_offset[f + 1] - g.face_vertex_offset[f] < 3) {
          return Error{ErrorCode::kInvalidArgument,
                       "grains: face " + std::to_string(f) + " has fewer than 3 vertices", ""};
        }
        for (std::int64_t e = g.face_vertex_offset[f]; e < g.face_vertex_offset[f + 1]; ++e) {
          if (g.face_vertices[e] < g.vertex_offset[k] || g.face_vertices[e] >= g.vertex_offset[k + 1]) {
            return Error{ErrorCode::kInvalidArgument,
                         "grains: face " + std::to_string(f) + " names a vertex of another grain", ""};
          }
        }
      }
    }
  } else if (!g.vertices_m.empty() || !g.face_vertices.empty()) {
    return Error{ErrorCode::kInvalidArgument, "grains: spheres have no polyhedron tables", ""};
  }
  for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
    const Snapshot& s = r.snapshots[k];
    RUNOUT_H5_CHECK_LEN(s.x_m, 3 * n);
    RUNOUT_H5_CHECK_LEN(s.q, 4 * n);
    RUNOUT_H5_CHECK_LEN(s.v_m_s, 3 * n);
    RUNOUT_H5_CHECK_LEN(s.omega_1_s, 3 * n);
  }
  if (r.series) {
    const Series& s = *r.series;
    const std::size_t t = s.size();
    RUNOUT_H5_CHECK_LEN(s.ke_trans_J, t);
    RUNOUT_H5_CHECK_LEN(s.ke_rot_J, t);
    RUNOUT_H5_CHECK_LEN(s.potential_J, t);
    RUNOUT_H5_CHECK_LEN(s.elastic_J, t);
    RUNOUT_H5_CHECK_LEN(s.dissipated_damping_J, t);
    RUNOUT_H5_CHECK_LEN(s.dissipated_friction_J, t);
    RUNOUT_H5_CHECK_LEN(s.dissipated_rolling_J, t);
    RUNOUT_H5_CHECK_LEN(s.front_radius_m, t);
    RUNOUT_H5_CHECK_LEN(s.active_contacts, t);
  }
  if (r.runout) {
    RUNOUT_H5_CHECK_LEN(r.runout->p_dm_1_m, r.runout->r_m.size());
    RUNOUT_H5_CHECK_LEN(r.runout->count, r.runout->r_m.size());
  }
  if (r.profile) {
    RUNOUT_H5_CHECK_LEN(r.profile->h_m, r.profile->r_m.size());
    RUNOUT_H5_CHECK_LEN(r.profile->count, r.profile->r_m.size());
  }
  if (r.contacts) {
    const std::size_t m = r.contacts->i.size();
    RUNOUT_H5_CHECK_LEN(r.contacts->j, m);
    RUNOUT_H5_CHECK_LEN(r.contacts->point_m, 3 * m);
    RUNOUT_H5_CHECK_LEN(r.contacts->force_N, 3 * m);
    RUNOUT_H5_CHECK_LEN(r.contacts->overlap_m, m);
  }
  if (r.correlation) {
    RUNOUT_H5_CHECK_LEN(r.correlation->g, r.correlation->z_m.size());
    RUNOUT_H5_CHECK_LEN(r.correlation->pairs, r.correlation->z_m.size());
  }
  if (r.force_network) {
    const ForceNetwork& f = *r.force_network;
    RUNOUT_H5_CHECK_LEN(f.layer_spanned, f.layer_z_m.size());
    RUNOUT_H5_CHECK_LEN(f.link_j, f.link_i.size());
    RUNOUT_H5_CHECK_LEN(f.link_force_N, f.link_i.size());
  }
  if (r.floor) RUNOUT_H5_CHECK_LEN(r.floor->x_m, 3 * r.floor->size());
  return true;
}

Result<bool> writeResults(const std::string& path, const ResultsFile& r) {
  if (auto v = validateResults(r); !v) return v.error();
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const SurfaceTopology surf = surfaceTopology(r.grains);
  detail::QuietErrors quiet;
  Sink s;
  {
    Hid file(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file.valid()) {
      s.fail("create " + tmp);
      return s.error();
    }
    const hid_t root = file.get();
    writeProvenance(s, root, r);
    writeGrains(s, root, r.grains, surf);
    writeSnapshots(s, root, r, surf);
    if (r.series) writeSeries(s, root, *r.series);
    if (r.runout) writeRunout(s, root, *r.runout);
    if (r.profile) writeProfile(s, root, *r.profile);
    if (r.contacts) writeContacts(s, root, *r.contacts);
    if (r.correlation) writeCorrelation(s, root, *r.correlation);
    if (r.force_network) writeForceNetwork(s, root, *r.force_network);
    if (r.floor) writeFloor(s, root, *r.floor);
    if (s.ok()) s.check(file.close(), "close " + tmp);
  }
  std::error_code ec;
  if (!s.ok()) {
    std::filesystem::remove(tmp, ec);
    return s.error();
  }
  if (auto synced = fsyncPath(tmp, O_RDONLY); !synced) {
    std::filesystem::remove(tmp, ec);
    return synced.error();
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return Error{ErrorCode::kIo, "cannot rename " + tmp + " to " + path, ""};
  }
  // The rename itself is durable once the folder is synced; a failure here leaves a whole file.
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  fsyncPath(dir.empty() ? "." : dir.string(), O_RDONLY | O_DIRECTORY);
  return true;
}

}  // namespace runout::h5io
