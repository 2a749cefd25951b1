// The step: one short function that runs the stages in order (see Solver::step), each timed.
// Velocity Verlet for translation; for rotation the symplectic splitting of Dullweber, Leimkuhler and
// McLachlan (J. Chem. Phys. 107, 5840, 1997): angular momentum kept in the world frame, the free
// rotation over dt split into exact rotations about the principal axes (x h/2, y h/2, z h, y h/2,
// x h/2). It conserves |L| exactly and keeps the energy error bounded for flat and elongated grains.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/contact/contact_law.h"
#include "engine/scene/record.h"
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
  /// A run stops when one contact's overlap exceeds this fraction of r_A + r_B (sphero-radii for
  /// polyhedra, radii for spheres): past it the cores interpenetrate and normals flip.
  double max_overlap_rel = 0.4;
  /// A grain whose centre falls below -this [m] has tunnelled through the floor: the run stops.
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

/// Why a run could not continue.
struct SolverFailure {
  bool failed = false;
  std::int64_t step = 0;
  int grain = -1;       ///< the grain at fault (-1: none in particular)
  int other = -1;       ///< the other grain of a contact (-1: none or a wall)
  std::string message;  ///< names the grain, the step and the likely cause
};

/// Counters and stage timings [s], MuJoCo-style: numerical trouble is counted, not printed.
struct SolverStats {
  std::int64_t steps = 0;
  std::int64_t rebuilds = 0;
  std::int64_t grain_pairs = 0;           ///< grain pairs in the Verlet list (last rebuild)
  std::int64_t feature_pairs = 0;         ///< feature pairs in the Verlet list (last rebuild)
  std::int64_t active_contacts = 0;       ///< touching feature pairs / sphere pairs at the last step
  std::int64_t max_springs_per_pair = 0;  ///< most simultaneous feature contacts of one grain pair
  std::int64_t feature_evals = 0;         ///< feature-pair distance evaluations, summed over all steps
  std::int64_t asleep = 0;  ///< grains asleep after the last step (SolverParams::sleep_speed_m_s)
  std::int64_t sleeping_grain_steps = 0;  ///< grains asleep, summed over all steps
  std::int64_t wakes = 0;                 ///< times a sleeping grain was woken by a moving neighbour
  enum Stage { kExternal, kBroad, kContacts, kWalls, kIntegrate, kChecks, kStageCount };
  std::array<double, kStageCount> stage_s{};  ///< wall time spent in each stage [s]
};

/// Advances a World in time. Owns the contact lists and their histories.
class Solver {
 public:
  /// `world` must outlive the solver; its derived fields (omega, world geometry) are refreshed here.
  Solver(World& world, const SolverParams& params);

  /// One time step. Returns false when the run cannot continue (see failure()).
  bool step();

  /// Delete the tube (instantaneous release). Its contact histories go with it.
  void removeTube();

  /// Simulated time [s].
  double time() const { return time_; }
  const SolverParams& params() const { return params_; }
  const SolverStats& stats() const { return stats_; }
  const SolverFailure& failure() const { return failure_; }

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
  /// the one the step applied (its dashpot uses that step's half-step velocity).
  void requestContactCapture(std::vector<ContactRecord>* out) { capture_ = out; }

  /// Force list rebuild on the next step (after the world was edited by hand).
  void invalidateLists() { need_rebuild_ = true; }

  /// Grain sleeping (SolverParams::sleep_speed_m_s): whether grain i is asleep now.
  bool asleep(int i) const { return sleeping_ && asleep_[i] != 0; }
  /// Wake every grain (the scene changed: a wall went, the world was edited).
  void wakeAll();

 private:
  struct FeaturePair {
    std::uint64_t key;  ///< (type, local feature a, local feature b), sorted within a grain pair
    int fa, fb;         ///< global feature indices (edge/vertex/face by type)
    Vec3 xi;            ///< tangential history [m]
    double d0;          ///< core feature distance at the last rebuild [m]
  };
  struct GrainPair {
    int a, b;           ///< a < b
    int begin, end;     ///< FeaturePair range (polyhedra)
    Vec3 xi;            ///< spheres: tangential history [m]
    Vec3 roll;          ///< spheres: rolling history [rad]
    bool touching;      ///< some feature touched at the last step (its histories may be non-zero)
    double d0_min;      ///< polyhedra: smallest feature distance d0 of the pair at the last rebuild [m]
    double sqrt_m_eff;  ///< sqrt(m_a m_b / (m_a + m_b)) [kg^0.5]
  };

  void rebuildLists();
  bool needsRebuild();
  /// kRecord bits: energy bookkeeping, contact capture. Compiled per combination so the plain step
  /// carries none of it.
  enum : int { kRecordEnergy = 1, kRecordContacts = 2 };
  void grainContacts();
  void wallContacts();
  template <int kRecord>
  void sphereContacts();
  template <int kRecord>
  void polyContacts();
  template <int kRecord>
  void sphereWalls();
  template <int kRecord>
  void polyWalls();
  /// Power of the dissipative contact forces at the current (full-step) velocities [W]: damping,
  /// tangential, rolling.
  std::array<double, 3> dissipativePower() const;
  /// Elastic energy split into normal, tangential, rolling [J].
  std::array<double, 3> elasticParts() const;
  void integrateFirstHalf();
  void integrateSecondHalf();
  /// After the second half kick: wake the grains flagged by the contact loops, put to sleep the ones
  /// slow for sleep_time_s.
  void updateSleep();
  /// In a contact loop, for a touching pair: a sleeping grain touched by a moving one wakes next step.
  void wakeIfPushed(int a, int b) {
    if (!sleeping_ || (asleep_[a] ^ asleep_[b]) == 0) return;
    const int s = asleep_[a] ? a : b;
    if (speed_[a + b - s] > params_.sleep_speed_m_s) wake_[s] = 1;
  }
  /// In a contact loop: skip a pair whose grains both sleep (not while a capture wants every contact).
  bool bothAsleep(int a, int b) const { return sleeping_ && !capture_ && (asleep_[a] & asleep_[b]) != 0; }
  bool checks();
  void computeForces();
  /// Record a failure. `during_step`: found while computing the step in progress (else after it).
  void fail(int grain, int other, const std::string& what, bool during_step = true);
  double gnFor(const ContactMaterial& m, double m_eff, int springs) const;

  World& w_;
  SolverParams params_;
  double time_ = 0.0;
  bool need_rebuild_ = true;
  bool primed_ = false;  ///< forces of the current configuration are in world.force
  bool tube_ = false;
  double zeta_gg_ = 0, zeta_gf_ = 0, zeta_gt_ = 0;
  SolverStats stats_;
  SolverFailure failure_;

  std::vector<GrainPair> pairs_;
  std::vector<FeaturePair> features_;
  // Hot copies for the contact loop, which scans every listed feature pair each step: the full records
  // (48 bytes) of a few 10^5 pairs stream megabytes per step; the contact loop reads only these
  // arrays (4 + 1 + 8 + 1 bytes a pair) and touches the record only for touching pairs.
  std::vector<float> feat_d0_;                ///< d0 rounded down to float [m]
  std::vector<std::uint8_t> feat_touch_;      ///< bit 0: touched at the last evaluation (xi may be non-zero)
  std::vector<std::array<int, 2>> feat_ref_;  ///< (fa, fb) of each feature pair
  std::vector<std::uint8_t> feat_type_;       ///< FeaturePairType of each feature pair
  std::vector<Vec3> x_ref_;                   ///< (ngrain) positions at the last rebuild
  std::vector<Quat> q_ref_;                   ///< (ngrain) orientations at the last rebuild
  std::vector<double> reach_;                 ///< (ngrain) farthest core vertex from the centre [m]
  /// Motion since the last rebuild, for polyhedra: features d0 apart then are at least
  /// d0 - |dx_a - dx_b| - rot_a - rot_b apart now, which lets the contact loop skip listed pairs that
  /// cannot touch without computing their distance.
  std::vector<Vec3> dx_;     ///< (ngrain) x - x_ref [m]
  std::vector<double> rot_;  ///< (ngrain) bound on the rotational displacement of a core point [m]
  // wall histories: per vertex for polyhedra, per grain for spheres
  std::vector<Vec3> floor_xi_, tube_xi_;                ///< tangential [m]
  std::vector<Vec3> floor_roll_, tube_roll_;            ///< rolling (spheres) [rad]
  std::vector<std::uint8_t> floor_touch_, tube_touch_;  ///< touching at the last step
  // scratch for the two-pass feature loop (no allocation per step once grown)
  struct Touch {
    int feature;
    Vec3 ca, cb;
    double dist2;
    bool first;
  };
  std::vector<Touch> touch_;
  std::vector<int> cell_start_, cell_grain_, grain_cell_;
  // grain sleeping (empty unless SolverParams::sleep_speed_m_s > 0)
  bool sleeping_ = false;
  std::vector<std::uint8_t> asleep_, wake_;  ///< (ngrain)
  std::vector<double> still_s_;              ///< (ngrain) time slow so far [s]
  std::vector<double> speed_;                ///< (ngrain) |v| + |omega| l after the last step [m/s]
  std::vector<double> lever_;                ///< (ngrain) l: centre to farthest surface point [m]
  std::vector<double> proj_a_, proj_b_;      ///< rebuild scratch: vertex projections
  std::vector<char> keep_a_, keep_b_;        ///< rebuild scratch: surviving vertices
  std::vector<int> edges_a_, edges_b_;       ///< rebuild scratch: surviving edges
  std::vector<double> face_c_;               ///< rebuild scratch: (nface) plane offsets n.x [m]
  // Energy account (track_energy only; empty otherwise). Per grain, the dissipative contact forces and
  // torques of the last force evaluation, so their work can be taken with the full-step velocities.
  std::vector<Vec3> e_fd_, e_td_;               ///< (ngrain) dashpot force, torque [N], [N m]
  std::vector<Vec3> e_ft_, e_tt_;               ///< (ngrain) tangential (friction spring) force, torque
  std::vector<Vec3> e_tr_;                      ///< (ngrain) rolling torque (spheres) [N m]
  std::array<double, 3> work_{};                ///< dt sum of the powers since the account started [J]
  std::array<double, 3> power_first_{};         ///< powers when the account started [W]
  std::array<double, 3> power_last_{};          ///< powers at the last step [W]
  double elastic_t0_ = 0.0, elastic_r0_ = 0.0;  ///< tangential, rolling energy at the start [J]
  bool account_ = false;
  std::vector<ContactRecord>* capture_ = nullptr;  ///< pending contact capture
};

}  // namespace runout::engine
