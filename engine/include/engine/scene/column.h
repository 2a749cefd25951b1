// The paper's scene: an axisymmetric column of grains on a floor, confined by a tube that is deleted at
// release (PHYSICS.md 1). Definition (ColumnDef) apart from state (World): buildColumn makes the world,
// runColumn releases it and runs to rest, reporting progress and honouring cancellation.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "engine/scene/record.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"

namespace runout::engine {

/// How a sphere column is built (docs/engine.md 10.1).
enum class SphereBuild {
  /// FCC lattice with kept_fraction of the sites: fast, but loose (solid fraction 0.32-0.42 at R_i/d = 5)
  /// and it compacts at release. The engine's default, so hand-built scenes and the golden runs keep
  /// their bits; the config's default is kPoured.
  kLattice,
  /// A random loose cloud settles in the tube, the grains above H_i are trimmed and the rest settles
  /// again: the settled column is H_i high to within a grain (the LIGGGHTS/Yade protocol).
  kPoured,
};

/// What the column stands on (docs/engine.md 7.1).
enum class FloorKind {
  kFlat,   ///< the plane z = 0
  kRough,  ///< a fixed layer of spheres of diameter d_m, tops at z = 0 (sphere and Voronoi columns)
};

/// The rough floor's extent for a column: R_i (1 + 2 R_paper) + 10 d, R_paper the run-out the paper's
/// laws give for this size and alpha (docs/engine.md 7.1) [m].
double roughFloorExtent(double R_i_m, double H_i_m, double d_m);

/// What the user asked for, in SI units, already validated (ranges are checked by the config layer).
struct ColumnDef {
  GrainShape model = GrainShape::kSpheroPolyhedron;
  double d_m = 0.002;                                ///< Voronoi lattice spacing / sphere diameter [m]
  double R_i_m = 0.01;                               ///< column radius [m]
  double H_i_m = 0.02;                               ///< column height [m]
  double kept_fraction = 0.8;                        ///< fraction of cells (or lattice sites) kept
  double regularity = 0.5;                           ///< Voronoi seed regularity q in [0, 1]
  double sphero_radius_m = 1e-4;                     ///< r_s [m]
  double polydispersity = 0.0;                       ///< spheres: diameters uniform in d (1 +- p/2)
  SphereBuild sphere_build = SphereBuild::kLattice;  ///< spheres only
  FloorKind floor = FloorKind::kFlat;                ///< kRough: a fixed layer of spheres of diameter d_m
  double density_kg_m3 = 2650.0;
  double restitution = 0.1;
  double k_n_N_m = 4e3;
  double k_t_ratio = 0.5;
  double mu_p = 0.4;
  double mu_w = 0.4;
  double mu_tube = 0.0;
  double mu_roll = 0.1;                                    ///< spheres only
  ContactModel contact_model = ContactModel::kFeatureSum;  ///< SolverParams::contact_model
  /// The contact law's conventions (docs/engine.md 11.1): kMechsys takes the linear zeta of e, the full
  /// damping coefficient on every feature spring, MechSys's pair stiffness and the projected history.
  LawConventions conventions = LawConventions::kRunout;
  double dt_safety = 0.05;  ///< dt = dt_safety sqrt(m_min / k_n)
  double skin_m = 1e-4;
  double stop_ke_fraction = 1e-5;  ///< at rest when KE < this * potential energy at release
  double stop_hold_s = 0.05;       ///< ... for this long [s]
  double t_max_s = 5.0;            ///< simulated time limit after release [s]
  double settle_s = 0.0;           ///< settling inside the tube before release [s]
  double sleep_speed_m_s = 0.0;    ///< grain sleeping below this speed (SolverParams); 0 = off [m/s]
  double sleep_hold_s = 0.02;      ///< ... held for this long [s]
  std::uint64_t seed = 1;
  int threads = 1;  ///< SolverParams::threads: 0 = every core; the result is the same on any count
};

/// How the scene was built.
struct ColumnBuildInfo {
  int n_grains = 0;
  int n_seeds = 0;                ///< Voronoi: seeds generated
  int n_seeds_inside = 0;         ///< Voronoi: seeds inside the column
  int n_deleted = 0;              ///< cells or lattice sites deleted at random
  int n_rejected_degenerate = 0;  ///< Voronoi cells rejected because their core degenerated
  double solid_fraction = 0.0;    ///< grain volume / (pi R_i^2 H_i), H_i the built height below
  double m_min_kg = 0.0;          ///< lightest grain
  double grains_volume_m3 = 0.0;
  /// Height of the built column [m]: the asked H_i for the lattice and Voronoi builds, the settled top
  /// (highest grain point) of a poured column. Its alpha = H_i_m / R_i is the alpha released.
  double H_i_m = 0.0;
  int n_poured = 0;             ///< poured: grains in the cloud
  int n_trimmed = 0;            ///< poured: grains above the asked height removed after the first settle
  double poured_top_m = 0.0;    ///< poured: top of the column after the first settle, before the trim [m]
  double pour_time_s = 0.0;     ///< poured: simulated time of both settles [s]
  std::int64_t pour_steps = 0;  ///< poured: steps of both settles
  int n_fixed = 0;              ///< rough floor: spheres in the fixed layer (not grains of the world)
  double floor_extent_m = 0.0;  ///< rough floor: the layer covers the disc of this radius [m]
  std::string build_error;      ///< non-empty: the build failed (the run reports it and does not start)
};

/// A built scene: the world and the solver parameters derived from the definition.
struct ColumnScene {
  World world;
  SolverParams params;
  ColumnBuildInfo info;
};

/// Build the packed column inside its tube (grains at rest). Deterministic for a given def and seed.
ColumnScene buildColumn(const ColumnDef& def);

/// The part of a run a progress report is about. The engine reports building, settling and collapsing;
/// kAnalysing is reported by the caller (pipeline/) after runColumn returns.
enum class RunPhase { kBuilding, kSettling, kCollapsing, kAnalysing };

/// Lower-case name: "building", "settling", "collapsing", "analysing" (PROTOCOL.md 5.12).
const char* runPhaseName(RunPhase p);

/// Progress of a run, about once per `progress_interval_s` of wall time, and once when a phase starts.
/// The estimates are stated in PROTOCOL.md 5.12 ("How progress is estimated"): settling counts steps;
/// the collapse extrapolates the kinetic energy's decay since its peak to the stop threshold (on a log
/// scale), before the peak it uses the column's free-fall time, and it never runs past t_max.
struct ColumnProgress {
  double fraction = 0.0;  ///< whole simulation: simulated time done over its current estimate, [0, 1]
  double time_s = 0.0;    ///< simulated time since release [s] (0 while building and settling)
  double kinetic_energy_J = 0.0;
  std::int64_t steps = 0;
  RunPhase phase = RunPhase::kCollapsing;
  std::optional<double> phase_fraction;  ///< share of this phase done, [0, 1]; nullopt when unknown
  std::optional<double> phase_eta_s;     ///< wall time to the end of this phase [s]; nullopt when unknown
  std::optional<double> eta_s;           ///< wall time to the end of the simulation [s]; nullopt: unknown
  double phase_time_s = 0.0;             ///< simulated time spent in this phase [s]
  /// how phase_fraction was estimated: "none", "steps", "free_fall", "ke_decay", "stop_hold",
  /// "time_limit", "outputs" (PROTOCOL.md 5.12)
  const char* estimate = "none";
};
/// Return false to cancel the run.
using ColumnProgressFn = std::function<bool(const ColumnProgress&)>;

enum class RunStatus {
  kAtRest,     ///< the stop rule fired: the pile is at rest
  kTimeLimit,  ///< t_max reached before the pile came to rest
  kCancelled,  ///< the progress callback asked to stop
  kFailed,     ///< numerical failure (message says which grain, step and likely cause)
};

/// Lower-case name: "at_rest", "time_limit", "cancelled", "failed".
const char* runStatusName(RunStatus s);

/// The outcome of a run. `scene.world` holds the final state.
struct ColumnRun {
  RunStatus status = RunStatus::kFailed;
  std::string message;
  ColumnScene scene;
  double dt_s = 0.0;
  double halt_time_s = 0.0;           ///< time after release when the pile came to rest [s]
  double end_time_s = 0.0;            ///< simulated time after release when the run ended [s]
  double released_potential_J = 0.0;  ///< sum m g z at release [J]
  double final_kinetic_J = 0.0;
  std::int64_t steps = 0;  ///< steps after release (plus settling steps)
  double wall_s = 0.0;
  SolverStats stats;
  RunRecord record;  ///< what RecordDef asked for (empty when nothing was asked)
};

/// Build, settle (if asked), release and run to rest or t_max.
ColumnRun runColumn(const ColumnDef& def, const ColumnProgressFn& progress = {},
                    double progress_interval_s = 1.0, const RecordDef& record = {});

/// Run an already built scene (tests and benchmarks build by hand).
ColumnRun runScene(ColumnScene scene, const ColumnDef& def, const ColumnProgressFn& progress = {},
                   double progress_interval_s = 1.0, const RecordDef& record = {});

}  // namespace runout::engine
