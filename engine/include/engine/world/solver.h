// The solver's API: what a step does (SolverParams), what it reports (SolverStats, SolverFailure,
// EnergyBudget) and the Solver that advances a World. Only the API lives here; the step's parts live in
// engine/src by concept (docs/engine.md has the map): step/ (orchestration, integrator, sleep, checks),
// broad/ (cell grid, Verlet list), narrow/ (feature distances), contact/ (store, law, kernel, walls),
// diagnostics/ (energy account).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/contact/contact_law.h"
#include "engine/world/contact_record.h"
#include "engine/world/failure.h"
#include "engine/world/memory.h"
#include "engine/world/rough_floor.h"
#include "engine/world/world.h"

namespace runout::engine {

/// What the step does, fixed for a run.
struct SolverParams {
  double dt_s = 1e-6;                    ///< time step [s]
  double skin_m = 2e-4;                  ///< Verlet skin: lists rebuilt once a grain moved skin/2 [m]
  Vec3 gravity = Vec3(0, 0, -kGravity);  ///< [m/s^2]
  bool floor = true;                     ///< the floor plane z = 0
  double tube_radius_m = 0.0;            ///< confining tube about the z axis; 0 = none [m]
  ContactMaterial grain_grain;           ///< mu = mu_p
  ContactMaterial grain_floor;           ///< mu = mu_w
  ContactMaterial grain_tube;            ///< mu = tube friction
  /// The law of sphero-polyhedral contacts (grain pairs and walls); spheres ignore it.
  ContactModel contact_model = ContactModel::kFeatureSum;
  /// The rough floor (docs/engine.md 7.1): with floor on and sphere_radius_m > 0 the floor is a fixed
  /// layer of spheres whose tops are at z = 0 instead of the plane, with grain_floor's law (spheres: the
  /// sphere pair; sphero-polyhedra: one contact at the core's closest point to each touching site).
  RoughFloorDef rough_floor;
  /// A run stops when one contact's overlap exceeds this fraction of r_A + r_B (sphero-radii for
  /// polyhedra, radii for spheres): past it the cores interpenetrate and normals flip.
  double max_overlap_rel = 0.4;
  /// A grain whose centre falls below -this [m] has tunnelled through the floor: the run stops. On the rough
  /// floor the depth is counted from the layer's bottom, z = -2 r_f.
  double floor_escape_m = 0.01;
  /// Account the work of the dashpots, of Coulomb sliding and (spheres) of the rolling springs, for
  /// Solver::energyBudget. Off by default: the contact loops are compiled without the bookkeeping,
  /// so a run that does not ask pays nothing.
  bool track_energy = false;
  /// Grain sleeping (docs/engine.md 14), off at 0: a grain whose speed |v| + |omega| l (l: its centre to
  /// its farthest surface point) stays below sleep_speed_m_s for sleep_time_s is frozen: not integrated,
  /// its contacts with other sleeping grains and with the walls not evaluated (their springs keep their
  /// state). A touching neighbour moving faster than sleep_speed_m_s wakes it; removing the tube wakes
  /// every grain. The kinetic energy a grain has when it falls asleep is counted as damping.
  double sleep_speed_m_s = 0.0;
  double sleep_time_s = 0.02;  ///< [s]
  /// Threads of the step (docs/engine.md "Threads"): >= 1 as given, 0 = every processor this process may
  /// run on. The result is bitwise the same for any count.
  int threads = 1;
};

/// The energy budget [J]: the current state (kinetic, potential, elastic) and the work dissipated since
/// Solver::startEnergyAccount. With velocity Verlet, total() stays at its starting value to O(dt^2)
/// (docs/engine.md, section 13).
struct EnergyBudget {
  double ke_trans = 0.0;             ///< sum 1/2 m v^2
  double ke_rot = 0.0;               ///< sum 1/2 omega . L
  double potential = 0.0;            ///< -sum m g . x (m g z for gravity along -z)
  double elastic_normal = 0.0;       ///< sum k_n delta^2 / 2 over touching contacts
  double elastic_tangential = 0.0;   ///< sum k_t |xi|^2 / 2
  double elastic_rolling = 0.0;      ///< spheres: sum k_r |theta|^2 / 2
  double dissipated_damping = 0.0;   ///< work against the normal dashpots (no tangential dashpot: g_t = 0)
  double dissipated_friction = 0.0;  ///< Coulomb sliding: tangential work minus the change in k_t |xi|^2 / 2
  double dissipated_rolling = 0.0;   ///< spheres: rolling work minus the change in k_r |theta|^2 / 2
  double kinetic() const { return ke_trans + ke_rot; }
  double elastic() const { return elastic_normal + elastic_tangential + elastic_rolling; }
  double dissipated() const { return dissipated_damping + dissipated_friction + dissipated_rolling; }
  /// Conserved to O(dt^2): kinetic + potential + elastic + dissipated.
  double total() const { return kinetic() + potential + elastic() + dissipated(); }
};

/// Counters and stage timings [s], MuJoCo-style: numerical trouble is counted, not printed.
struct SolverStats {
  std::int64_t steps = 0;
  std::int64_t rebuilds = 0;              ///< list rebuilds, full or partial
  std::int64_t partial_rebuilds = 0;      ///< of them, those that re-listed only the grains that had moved
  std::int64_t relisted_grains = 0;       ///< grains re-listed, summed over the rebuilds
  std::int64_t grain_pairs = 0;           ///< grain pairs in the Verlet list (last rebuild)
  std::int64_t feature_pairs = 0;         ///< feature pairs in the Verlet list (last rebuild)
  std::int64_t active_contacts = 0;       ///< touching feature pairs / sphere pairs at the last step
  std::int64_t max_springs_per_pair = 0;  ///< most simultaneous feature contacts of one grain pair
  std::int64_t feature_evals = 0;         ///< feature-pair distance evaluations, summed over all steps
  std::int64_t asleep = 0;  ///< grains asleep after the last step (SolverParams::sleep_speed_m_s)
  std::int64_t sleeping_grain_steps = 0;  ///< grains asleep, summed over all steps
  std::int64_t wakes = 0;                 ///< times a sleeping grain was woken by a moving neighbour
  std::int64_t fixed_grains = 0;          ///< spheres of the rough floor's fixed layer (0: flat floor)
  /// grain-to-fixed-sphere distance evaluations, summed over all steps: the whole cost of the fixed layer
  /// (no fixed sphere is integrated, listed or paired with another fixed sphere)
  std::int64_t floor_site_evals = 0;
  /// kContacts: grain pairs and their per-grain gather; kWalls: the wall loop.
  enum Stage { kExternal, kBroad, kContacts, kWalls, kIntegrate, kChecks, kStageCount };
  std::array<double, kStageCount> stage_s{};  ///< wall time spent in each stage [s]
  double rebuild_s = 0.0;  ///< of kBroad, the list rebuilds and the history merge (the rest: the trigger) [s]
};

/// Advances a World in time. Owns the contact lists and their histories.
class Solver {
 public:
  /// `world` must outlive the solver; its derived fields (omega, world geometry) are refreshed here.
  Solver(World& world, const SolverParams& params);
  ~Solver();
  Solver(const Solver&) = delete;
  Solver& operator=(const Solver&) = delete;

  /// One time step. Returns false when the run cannot continue (see failure()).
  bool step();

  /// Delete the tube (instantaneous release). Its contact histories go with it.
  void removeTube();

  /// The rough floor's fixed layer (SolverParams::rough_floor); empty for a flat floor. Read only: the
  /// step never writes it.
  const RoughFloorLattice& roughFloor() const;

  /// Simulated time [s].
  double time() const;
  const SolverParams& params() const;
  const SolverStats& stats() const;
  const SolverFailure& failure() const;
  /// The thread count the step uses (SolverParams::threads resolved).
  int threads() const;

  /// Elastic energy stored in the contact springs of the current configuration: sum of k_n delta^2 / 2
  /// over touching feature pairs (and wall contacts) plus k_t |xi|^2 / 2 of their tangential springs
  /// and (spheres) k_r |theta|^2 / 2 of their rolling springs [J]. Diagnostics and tests; walks all
  /// lists, not for the hot path.
  double elasticEnergy() const;

  /// Evaluate the forces of the current configuration if they are stale (the next step() would do it
  /// first). A pending contact capture is filled here. Changes nothing that step() would not.
  void primeForces();

  /// Start the dissipation account (needs SolverParams::track_energy): primes the forces, zeroes the
  /// accumulated work and takes the tangential and rolling spring energy stored now as the reference.
  void startEnergyAccount();

  /// The budget now (needs track_energy and startEnergyAccount). Walks all lists, like elasticEnergy.
  EnergyBudget energyBudget() const;

  /// Record every touching contact of the next force evaluation (primeForces, or the end-of-step one
  /// of the next step()) into `out`, cleared first; then the request lapses. The force on grain i is
  /// the one the step applied (its dashpot uses that step's half-step velocity). The evaluation that
  /// captures runs its contact loops on one thread, so the records come in list order.
  void requestContactCapture(std::vector<ContactRecord>* out);

  /// Force list rebuild on the next step (after the world was edited by hand: positions, and also
  /// velocities or forces, from which a sphere step on more than one thread predicts the next step's
  /// rebuild test, docs/engine.md 15 "The fused step"; wakeAll and removeTube drop the prediction too).
  void invalidateLists();

  /// The heap held now, by component: the world's arrays (per grain, shape table, world geometry) and each
  /// part of the solver (Verlet list, contact store, patch law, walls, scratch). docs/engine.md 17 tabulates
  /// them per grain. Walks the containers; not for the hot path.
  std::vector<MemoryItem> memoryUse() const;

  /// Grain sleeping (SolverParams::sleep_speed_m_s): whether grain i is asleep now.
  bool asleep(int i) const;
  /// Wake every grain (the scene changed: a wall went, the world was edited).
  void wakeAll();

  struct Impl;  ///< engine/src/step/solver_impl.h

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace runout::engine
