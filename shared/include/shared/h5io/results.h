// The results file of one run (results.h5): what a run recorded and what the pipeline computed from it,
// in one versioned HDF5 file. docs/results-format.md is the reference for every group, dataset and
// attribute; this header is its C++ face. Plain data (no engine types): the server's pipeline fills a
// ResultsFile, the client reads one back for plots.
//
// Arrays of vectors are flat and row-major: a field documented "(N x 3)" holds 3 N doubles, grain k's
// vector at [3k, 3k + 3). Units are SI throughout.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "shared/base/status.h"

namespace runout::h5io {

/// The value of the root attribute `schema_version`. The number is the major version: a reader of
/// version 1 reads every file whose id is "runout.results/1" (additions keep the id; a removal, rename or
/// change of meaning makes it "runout.results/2").
inline constexpr const char* kSchemaVersion = "runout.results/1";

/// Root attributes: the canonical config and where the file came from.
struct Provenance {
  std::string config_json;     ///< canonical column config (docs/config.md, "Canonical form")
  std::string summary_json;    ///< summary.json of the run, as written beside the file
  std::string runout_version;  ///< version of the code that wrote the file
  std::string engine_version;  ///< version of the engine that ran (same build today)
  std::uint64_t seed = 0;      ///< the config's RNG seed
  std::string host;            ///< host name of the machine that ran the job
  std::string created_at;      ///< when the file was written, ISO 8601 UTC ("2026-12-13T18:40:10Z")
  std::string run_status;      ///< "at_rest" | "time_limit" | "cancelled" | "failed"
  double dt_s = 0.0;           ///< solver time step [s]
  double end_time_s = 0.0;     ///< simulated time after release when the run ended [s]
  double wall_s = 0.0;         ///< wall time of the run [s]
};

/// Grain shape family, the attribute /grains@shape.
enum class GrainShape {
  kSphere,           ///< "sphere": radius only
  kSpheroPolyhedron  ///< "sphero_polyhedron": core polyhedron (+) ball(sphero radius)
};

/// /grains: constants of every grain, and for sphero-polyhedra the core shape in the body frame
/// (principal axes, centre of mass at the origin). N grains, V vertices, F faces.
struct GrainTable {
  GrainShape shape = GrainShape::kSphere;
  std::vector<std::int64_t> id;        ///< (N) grain id (its index in every per-grain array)
  std::vector<double> mass_kg;         ///< (N) [kg]
  std::vector<double> volume_m3;       ///< (N) [m^3]
  std::vector<double> bound_radius_m;  ///< (N) radius of a ball about the centre holding the grain [m]
  std::vector<double> radius_m;        ///< (N) spheres: radius; polyhedra: sphero-radius r_s [m]
  std::vector<double> inertia_kg_m2;   ///< (N x 3) principal moments of inertia, body frame [kg m^2]
  // Sphero-polyhedra only (empty for spheres):
  std::vector<std::int64_t> vertex_offset;       ///< (N+1) grain k's vertices are [vertex_offset[k], [k+1])
  std::vector<double> vertices_m;                ///< (V x 3) core vertices, body frame [m]
  std::vector<std::int64_t> face_offset;         ///< (N+1) grain k's faces are [face_offset[k], [k+1])
  std::vector<std::int64_t> face_vertex_offset;  ///< (F+1) face f's ring is face_vertices[[f], [f+1])
  std::vector<std::int64_t> face_vertices;       ///< vertex rings, counter-clockwise seen from outside;
                                                 ///< indices into vertices_m (global, not per grain)

  std::size_t size() const { return id.size(); }
};

/// /snapshots/NNNN: the state of every grain at one time.
struct Snapshot {
  double t_s = 0.0;               ///< time after release [s]
  std::vector<double> x_m;        ///< (N x 3) centre of mass [m]
  std::vector<double> q;          ///< (N x 4) orientation body -> world, unit quaternion (w, x, y, z)
  std::vector<double> v_m_s;      ///< (N x 3) velocity [m/s]
  std::vector<double> omega_1_s;  ///< (N x 3) angular velocity, world frame [1/s]
  /// (V x 3) world-frame vertices of the visual surface (sphero-polyhedra; see surface.h). Filled by the
  /// reader; the writer computes it from the grain table and ignores this field.
  std::vector<double> surface_points_m;
};

/// /series: the time series, one entry per sample (T samples).
struct Series {
  std::vector<double> t_s;                    ///< (T) time after release [s]
  std::vector<double> ke_trans_J;             ///< (T) sum 1/2 m v^2 [J]
  std::vector<double> ke_rot_J;               ///< (T) sum 1/2 omega . L [J]
  std::vector<double> potential_J;            ///< (T) sum m g z [J]
  std::vector<double> elastic_J;              ///< (T) energy stored in the contact springs [J]
  std::vector<double> dissipated_damping_J;   ///< (T) work against the dashpots since release [J]
  std::vector<double> dissipated_friction_J;  ///< (T) work lost to Coulomb sliding since release [J]
  std::vector<double> dissipated_rolling_J;   ///< (T) work lost to rolling resistance since release [J]
  std::vector<double> front_radius_m;  ///< (T) largest horizontal distance of a centre from the axis [m]
  std::vector<std::int64_t> active_contacts;  ///< (T) touching contacts
  /// Energy budget over the series (attributes of /series; absent when it was not computed).
  struct Budget {
    double initial_J = 0.0;       ///< mechanical energy at the first sample [J]
    double released_J = 0.0;      ///< potential energy at the first sample minus at the last [J]
    double max_residual_J = 0.0;  ///< max |budget residual| over the series [J]
    double dissipated_J = 0.0;    ///< damping + friction + rolling dissipated over the series [J]
    double closure_rel = 0.0;     ///< max_residual_J / dissipated_J [-] (0 when nothing was dissipated)
    double damping_fraction = 0.0, friction_fraction = 0.0, rolling_fraction = 0.0;  ///< of dissipated
  };
  std::optional<Budget> budget;

  std::size_t size() const { return t_s.size(); }
};

/// /runout: the paper's run-out histogram (Man et al. 2021, 2.2) of the final state. K bins.
struct RunoutHistogram {
  std::vector<double> r_m;          ///< (K) bin centres [m]
  std::vector<double> p_dm_1_m;     ///< (K) P_dm(r) = N(bin) / (r N_total) [1/m]
  std::vector<std::int64_t> count;  ///< (K) grains per bin
  double bin_width_m = 0.0;         ///< dr [m]
  double threshold = 0.0;           ///< R_inf rule: P_dm >= threshold * max P_dm
  double R_inf_m = 0.0;             ///< final radius [m]
  double R_i_m = 0.0;               ///< initial column radius [m]
  std::int64_t n_total = 0;         ///< grains counted
};

/// /profile: the deposit height h(r) of the final state. K bins.
struct DepositProfile {
  std::vector<double> r_m;          ///< (K) bin centres [m]
  std::vector<double> h_m;          ///< (K) deposit height in the annulus [m]
  std::vector<std::int64_t> count;  ///< (K) grains per bin
  double bin_width_m = 0.0;         ///< [m]
};

/// /contacts: every touching contact at one time. M contacts.
struct ContactSnapshot {
  double t_s = 0.0;               ///< time after release [s]
  std::vector<std::int64_t> i;    ///< (M) first grain
  std::vector<std::int64_t> j;    ///< (M) second grain; -1 = floor, -2 = tube
  std::vector<double> point_m;    ///< (M x 3) contact point [m]
  std::vector<double> force_N;    ///< (M x 3) force on grain i from j [N]
  std::vector<double> overlap_m;  ///< (M) normal overlap [m]
};

/// /correlation: the vertical displacement correlation G(z) and its fit A exp(-z / xi). K bins.
struct Correlation {
  std::vector<double> z_m;          ///< (K) bin centres [m]
  std::vector<double> g;            ///< (K) G(z) [-]
  std::vector<std::int64_t> pairs;  ///< (K) pairs in the bin
  double t_s = 0.0;                 ///< time of the grain state [s]
  double dt_s = 0.0;                ///< dz = v_z dt with this dt [s]
  double mean_abs_dz_m = 0.0;       ///< < |dz| > [m]
  double A = 0.0;                   ///< fit amplitude [-]
  double xi_m = 0.0;                ///< correlation length [m]
  double H_t_m = 0.0;               ///< column height at t_s (max z + bound radius) [m]
  double xi_over_H_t = 0.0;         ///< [-]
  bool fit_ok = false;              ///< the fit converged to a decay
};

/// /force_network: the strong force network of the contact snapshot (links above the mean force).
struct ForceNetwork {
  double t_s = 0.0;                         ///< time of the contact snapshot [s]
  double mean_force_N = 0.0;                ///< mean grain-pair force [N]
  std::int64_t n_links = 0;                 ///< grain pairs in contact (force > 0)
  std::int64_t n_walls = 0;                 ///< grain-wall contacts seen (not part of the network)
  std::int64_t n_strong = 0;                ///< pairs above the mean force
  double h_s_m = 0.0;                       ///< height of the region the strong network spans [m]
  double strong_top_m = 0.0;                ///< highest point of a strong link [m]
  double H_t_m = 0.0;                       ///< column height at t_s [m]
  bool ok = false;                          ///< the analysis could run (enough links)
  std::string message;                      ///< why not, when !ok
  std::vector<double> layer_z_m;            ///< (L) bottom of each horizontal layer tested [m]
  std::vector<std::uint8_t> layer_spanned;  ///< (L) 1 where the strong network spans the layer
  std::vector<std::int64_t> link_i;         ///< (P) first grain of each grain pair
  std::vector<std::int64_t> link_j;         ///< (P) second grain
  std::vector<double> link_force_N;         ///< (P) magnitude of the summed pair force [N]
};

/// /floor: the rough floor's fixed layer (docs/engine.md 7.1), written once: its spheres never move.
/// Absent for a flat floor (the plane z = 0). F fixed spheres.
struct FixedLayer {
  std::vector<double> x_m;       ///< (F x 3) centres [m]; their tops are at z = 0
  std::vector<double> radius_m;  ///< (F) radius of each fixed sphere (all equal today) [m]
  double extent_m = 0.0;         ///< the layer covers the disc of this radius about the axis [m]

  std::size_t size() const { return radius_m.size(); }
};

/// One results file in memory.
struct ResultsFile {
  std::string schema_version = kSchemaVersion;  ///< as read; the writer always writes kSchemaVersion
  Provenance provenance;
  GrainTable grains;
  std::vector<Snapshot> snapshots;  ///< in time order
  std::optional<Series> series;
  std::optional<RunoutHistogram> runout;
  std::optional<DepositProfile> profile;
  std::optional<ContactSnapshot> contacts;
  std::optional<Correlation> correlation;
  std::optional<ForceNetwork> force_network;
  std::optional<FixedLayer> floor;  ///< the rough floor; absent for a flat one
};

/// Check that every array has the length its count says (N, V, F, T, K, M, ...). The writer runs it
/// first; kInvalidArgument names the field.
Result<bool> validateResults(const ResultsFile& results);

/// Write `results` to `path`: to "path.tmp.<pid>" first, closed and fsynced, then renamed over `path`, so
/// a crash never leaves a half file under the final name. Errors (kIo, kInvalidArgument) name the
/// HDF5 object and the library's message.
Result<bool> writeResults(const std::string& path, const ResultsFile& results);

/// What readResults loads. The small parts (provenance, series, run-out, profile, correlation, force
/// network) are always read; the bulky ones on request.
struct ReadOptions {
  bool grains = true;     ///< /grains
  bool snapshots = true;  ///< /snapshots (with surface_points when present)
  bool contacts = true;   ///< /contacts
};

/// Read a results file. Fails (kInvalidArgument) on another schema major version, a missing required
/// object, or an array of the wrong shape; kIo when the file cannot be opened.
Result<ResultsFile> readResults(const std::string& path, const ReadOptions& options = {});

/// The group name of snapshot k under /snapshots: "0000", "0001", ... (zero-padded to 4 digits).
std::string snapshotName(std::size_t k);

/// "sphere" | "sphero_polyhedron".
const char* grainShapeName(GrainShape shape);

}  // namespace runout::h5io
