// The column config: what a user submits to run one collapse. Plain data in SI units, the wire form of
// a job. Decoded and validated from JSON once (decodeColumnConfig); after that every field is in range.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "shared/base/status.h"

namespace runout::proto {

/// The grain shape family. JSON: "voronoi" | "sphere".
enum class GrainModel {
  kVoronoi,  ///< sphero-polyhedra cut from a jittered Voronoi tessellation of the column
  kSphere,   ///< spheres
};

/// How a sphere column is built (docs/engine.md 10.1). JSON: "poured" | "lattice".
enum class SphereBuild {
  kPoured,   ///< a random cloud settles in the tube, trimmed to H_i: the paper's protocol (default)
  kLattice,  ///< FCC lattice with kept_fraction of the sites: faster, loose (solid fraction 0.3-0.45)
};

/// Contact-law conventions (docs/engine.md 11.1). JSON: "runout" | "mechsys".
enum class Conventions {
  kRunout,   ///< restitution exact for any number of feature springs (default)
  kMechsys,  ///< the paper's MechSys: linear zeta, full damping on every feature spring, projected history
};

/// What the column stands on (docs/engine.md 7.1). JSON: "flat" | "rough".
enum class Floor {
  kFlat,   ///< the plane z = 0 (default)
  kRough,  ///< a fixed layer of spheres of diameter d_m on a hexagonal lattice, tops at z = 0
};

/// "poured" | "lattice", "runout" | "mechsys", "flat" | "rough".
const char* sphereBuildName(SphereBuild b);
const char* conventionsName(Conventions c);
const char* floorName(Floor f);

/// Fidelity presets (docs/speed-accuracy.md measures them). A preset sets the defaults of the speed knobs
/// (dt_safety, skin_rel, stop_ke_fraction, stop_hold_s, series_interval_s); a field given explicitly
/// overrides its preset value. JSON: "draft" | "standard" | "reference".
enum class Preset {
  kDraft,      ///< "draft": dt_safety 0.1, stop at KE < 1e-4 PE held 0.02 s, series every 10 ms
  kStandard,   ///< "standard" (default): dt_safety 0.05, KE < 1e-5 PE held 0.05 s, series every 5 ms
  kReference,  ///< "reference": dt_safety 0.025, KE < 1e-6 PE held 0.1 s, series every 5 ms
};

/// "draft" | "standard" | "reference".
const char* presetName(Preset preset);

/// The contact law of sphero-polyhedra (docs/patch-contacts.md; spheres ignore it). JSON: "feature_sum" |
/// "patch".
enum class ContactModel {
  kFeatureSum,  ///< "feature_sum" (default): every touching feature pair a spring (MechSys), the reference
  kPatch,       ///< "patch": one contact manifold per grain pair, stiffness k_n whatever touches
};

/// One column collapse, as the user asked for it. Field names match the JSON keys (see
/// docs/config.md); every field has a default except the ones marked required.
struct ColumnConfig {
  GrainModel grain_model = GrainModel::kVoronoi;  ///< "voronoi" | "sphere" (required)
  Preset preset = Preset::kStandard;              ///< the speed knobs' defaults (see Preset)
  /// grain size: Voronoi lattice spacing / sphere diameter [m], (1e-6, 1] (required)
  double d_m = 0.002;
  /// column radius [m], (0, 100], and R_i / d in [1, 1000]; JSON gives R_i_m or R_i_over_d = R_i / d
  /// (exactly one required)
  double R_i_m = 0.01;
  /// column height [m], (0, 1000], and alpha = H_i / R_i in (0, 100]; JSON gives H_i_m or alpha
  /// (exactly one required)
  double H_i_m = 0.02;
  double kept_fraction = 0.8;       ///< fraction of Voronoi cells kept after random deletion, (0, 1]
  double regularity = 0.5;          ///< seed regularity q in [0, 1]: 1 = cubic lattice, 0 = fully jittered
  double sphero_radius_rel = 0.05;  ///< sphero-radius r_s / d, (0, 0.25]
  double polydispersity = 0.0;      ///< spheres: diameters uniform in d*(1 +- p/2), p in [0, 0.5]
  SphereBuild sphere_build = SphereBuild::kPoured;  ///< spheres only: "poured" (default) | "lattice"
  Conventions conventions = Conventions::kRunout;   ///< "runout" (default) | "mechsys"
  Floor floor = Floor::kFlat;                       ///< "flat" (default) | "rough" (either grain model)
  double density_kg_m3 = 2650.0;                    ///< grain density [kg/m^3], [1, 1e5]
  double restitution = 0.1;                         ///< normal coefficient of restitution e, (0, 1]
  double k_n_N_m = 4.0e3;                           ///< normal contact stiffness per contact [N/m], (0, 1e12]
  double k_t_ratio = 0.5;                           ///< k_t / k_n, [0, 1]
  double mu_p = 0.4;                                ///< grain-grain friction coefficient, [0, 2]
  double mu_w = 0.4;                                ///< grain-floor friction coefficient, [0, 2]
  double mu_tube = 0.0;                             ///< grain-tube friction coefficient, [0, 2]
  double mu_roll = 0.1;                             ///< spheres only: rolling-resistance coefficient, [0, 1]
  /// "feature_sum" | "patch" (Voronoi grains; spheres ignore it). Not part of the canonical encoding when
  /// feature_sum, so the encodings (and cache keys) of configs written before it stay as they were.
  ContactModel contact_model = ContactModel::kFeatureSum;
  double dt_safety = 0.05;         ///< dt = dt_safety * sqrt(m_min / k_n), (0, 0.3]
  double skin_rel = 0.05;          ///< Verlet skin / d, (0, 1]
  double stop_ke_fraction = 1e-5;  ///< at rest when KE < this * released potential energy, (0, 0.1]
  double stop_hold_s = 0.05;       ///< ... held for this long [s], [0, 10]
  double t_max_s = 5.0;            ///< hard stop in simulated time [s], (0, 1000]
  double settle_s = 0.0;           ///< settle inside the tube before release [s], [0, 10]
  /// grain sleeping: a grain slower than this * sqrt(g d) for sleep_hold_s is frozen until a moving
  /// neighbour touches it (docs/engine.md 14), [0, 0.1]; 0 = off (every preset)
  double sleep_speed_rel = 0.0;
  double sleep_hold_s = 0.02;        ///< ... held for this long [s], (0, 10]
  std::uint64_t seed = 1;            ///< RNG seed for seeds jitter, deletion, sphere placement, any uint64
  std::int64_t max_grains = 200000;  ///< refuse scenes estimated above this many grains, [1, 10^7]
  /// threads of the run's step, [1, 256], or 0 = every core the process may use; the result is bitwise
  /// the same for any count (docs/engine.md "Threads"). Not part of the canonical encoding when 1.
  int threads = 1;

  // What the run records and how it is analysed (docs/config.md, "Recording and analysis"; the results
  // file is docs/results-format.md). Times are simulated seconds after release.
  /// time-series cadence (energy budget, front) [s], [0, 10]; 0 = no time series; at most 10^6 samples
  /// over t_max_s
  double series_interval_s = 0.005;
  /// grain snapshots at these times [s]: at most 1000 entries, strictly increasing, each in [0, t_max_s]
  std::vector<double> snapshot_times_s;
  bool final_snapshot = true;  ///< also a snapshot of the final state
  /// contact snapshot and strong force network at this time [s]: -1 = none, else [0, t_max_s]
  double contact_snapshot_s = -1.0;
  /// displacement correlation G(z) at this time [s]: -1 = none, else [0, t_max_s] (the paper: 0.05)
  double correlation_t_s = -1.0;
  double runout_bin_rel = 1.0;     ///< run-out histogram (and deposit profile) bin width / d, (0, 10]
  double runout_threshold = 0.05;  ///< R_inf: largest r with P_dm >= this * max P_dm, (0, 1)
  double alpha_eff_beta = 2.0;     ///< beta in alpha_eff = alpha (mu_w + beta mu_p)^(-1/2), [0, 10]
  bool results_h5 = true;          ///< write results.h5 and results.xdmf
};

/// Parse and validate a JSON text (at most 1 MiB). Errors name the JSON path and the allowed range; the
/// first error found is returned, in a fixed order (see docs/config.md, "Errors").
Result<ColumnConfig> decodeColumnConfig(const std::string& json_text);

/// The number of grains the scene of a valid config is estimated at, from the column volume (the estimate
/// max_grains and the output bound are checked against; the built scene differs by some per cent).
double estimatedGrains(const ColumnConfig& config);

/// The canonical JSON form (every field, sorted keys, R_i_m and H_i_m, no alternatives).
std::string encodeColumnConfig(const ColumnConfig& config);

}  // namespace runout::proto
