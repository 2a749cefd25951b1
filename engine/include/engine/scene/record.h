// What a run records besides its final state: time series of the energy budget and the front, snapshots
// of the grains, one contact snapshot, the velocities for the displacement correlation. Each record is
// made only when RecordDef asks for it ("model only what the scene requires": a job that asks for
// nothing pays nothing). Plain data; the pipeline turns it into the HDF5 results file
// (docs/results-format.md).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/base/math.h"
#include "engine/world/contact_record.h"

namespace runout::engine {

/// What to record during a run. Times are simulated seconds after release (t = 0 at release). Each
/// record is taken at the first step at or after its time (t = 0: the released state); a record whose
/// time the run does not reach (it came to rest, hit t_max, was cancelled or failed first) is absent,
/// never empty. Recording does not change the trajectory (bitwise).
struct RecordDef {
  /// Time series (energy budget, front radius) every this many seconds; <= 0: no time series. Energy
  /// dissipation is accumulated by the solver only when the series is on (SolverParams::track_energy).
  /// Samples at t = 0, at the first step at or after each k * interval, and at the end of the run
  /// (unless it failed).
  double series_interval_s = 0.0;
  /// Grain snapshots (positions, orientations, velocities, angular velocities) at these times; a time
  /// beyond the end of the run is skipped.
  std::vector<double> snapshot_times_s;
  /// Also a snapshot of the final state: the last of RunRecord::snapshots (not taken when the run failed).
  bool final_snapshot = false;
  /// Contact snapshot (pairs, points, forces) at this time; < 0: none.
  double contact_snapshot_s = -1.0;
  /// Grain state for the displacement correlation G(z) at this time (0.05 s in the paper;
  /// docs/results-format.md); < 0: none.
  double correlation_time_s = -1.0;
};

/// One sample of the time series. Energies in J; the budget closes when
/// ke_trans + ke_rot + potential + elastic + dissipated_damping + dissipated_friction + dissipated_rolling
/// stays equal to its value at release (floor and tube work nothing: they do not move). With velocity
/// Verlet it does so to O(dt^2): docs/engine.md, "Recording and the energy budget".
struct SeriesSample {
  double t_s = 0.0;          ///< time after release [s]
  double ke_trans_J = 0.0;   ///< sum 1/2 m v^2
  double ke_rot_J = 0.0;     ///< sum 1/2 omega . L
  double potential_J = 0.0;  ///< sum m g z (z from the floor)
  /// energy stored in the normal and tangential springs (and, spheres, the rolling springs)
  double elastic_J = 0.0;
  /// work done against the normal and tangential dashpots since release (the law has no tangential
  /// dashpot, g_t = 0: in practice the normal dashpots)
  double dissipated_damping_J = 0.0;
  double dissipated_friction_J = 0.0;  ///< work lost to Coulomb sliding since release
  double dissipated_rolling_J = 0.0;   ///< spheres: work lost to rolling/twisting plastic slip since release
  double front_radius_m = 0.0;         ///< largest horizontal distance of a grain centre from the axis [m]
  std::int64_t active_contacts = 0;  ///< touching grain-grain feature (or sphere) contacts, walls not counted
};

/// The state of every grain at one time.
struct GrainSnapshot {
  double t_s = 0.0;
  std::vector<Vec3> x;      ///< centre of mass [m]
  std::vector<Quat> q;      ///< orientation body -> world
  std::vector<Vec3> v;      ///< velocity [m/s]
  std::vector<Vec3> omega;  ///< angular velocity, world frame [1/s]
};

struct ContactSnapshot {
  double t_s = 0.0;
  std::vector<ContactRecord> contacts;
  std::vector<Vec3> x;  ///< grain centres at t_s [m], for the force network
  std::vector<Quat> q;  ///< orientations at t_s, for the column height (the grains' real tops)
};

/// Everything recorded during one run, in time order.
struct RunRecord {
  std::vector<SeriesSample> series;
  std::vector<GrainSnapshot> snapshots;
  std::optional<ContactSnapshot> contacts;
  std::optional<GrainSnapshot> correlation;  ///< grain state at correlation_time_s
};

}  // namespace runout::engine
