// Solver: orchestration only. Each stage is one call into its concept's folder, timed by a StageTimer.
#include "engine/world/solver.h"

#include <chrono>
#include <sstream>

#include "base/parallel.h"
#include "contact/law/law.h"
#include "contact/overlap_message.h"
#include "engine/base/assert.h"
#include "step/checks.h"
#include "step/integrate.h"
#include "step/solver_impl.h"
#include "world/heap_bytes.h"

namespace runout::engine {
namespace {

using Clock = std::chrono::steady_clock;

class StageTimer {
 public:
  explicit StageTimer(double& acc) : acc_(acc), t0_(Clock::now()) {}
  ~StageTimer() { acc_ += std::chrono::duration<double>(Clock::now() - t0_).count(); }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double& acc_;
  Clock::time_point t0_;
};

Wall floorWall(const SolverParams& p) {
  Wall w;
  w.shape = Wall::Shape::kPlaneZ0;
  w.material = p.grain_floor;
  w.record_id = kContactFloor;
  w.overlap_kind = FailureKind::kFloorOverlap;
  w.overlap_hint = kFloorOverlapHint;
  return w;
}

Wall tubeWall(const SolverParams& p) {
  Wall w;
  w.shape = Wall::Shape::kTubeInside;
  w.radius_m = p.tube_radius_m;
  w.material = p.grain_tube;
  w.record_id = kContactTube;
  w.overlap_kind = FailureKind::kTubeOverlap;
  w.overlap_hint = kTubeOverlapHint;
  return w;
}

}  // namespace

const char* failureKindName(FailureKind k) {
  switch (k) {
    case FailureKind::kNone:
      return "none";
    case FailureKind::kGrainOverlap:
      return "grain_overlap";
    case FailureKind::kCoresTouch:
      return "cores_touch";
    case FailureKind::kFloorOverlap:
      return "floor_overlap";
    case FailureKind::kTubeOverlap:
      return "tube_overlap";
    case FailureKind::kNotFinite:
      return "not_finite";
    case FailureKind::kFellThroughFloor:
      return "fell_through_floor";
    case FailureKind::kShapeTooLarge:
      return "shape_too_large";
    case FailureKind::kLeftFloor:
      return "left_floor";
  }
  return "none";
}

Solver::Impl::Impl(World& world, const SolverParams& p)
    : w(world), params(p), threads(resolveThreads(p.threads)) {
  const int n = w.size();
  w.force.assign(n, Vec3::Zero());
  w.torque.assign(n, Vec3::Zero());
  if (static_cast<int>(w.omega.size()) != n) w.omega.assign(n, Vec3::Zero());
  if (w.shape == GrainShape::kSpheroPolyhedron) {
    w.vert_world.resize(w.shapes.vertCount());
    w.normal_world.resize(w.shapes.faceCount());
  }
  // The patch law's shapes first: the walls keep the histories of the law that runs.
  if (params.contact_model == ContactModel::kPatch && w.shape == GrainShape::kSpheroPolyhedron) {
    const std::string err = patch.init(w);
    if (!err.empty()) {
      failure.failed = true;
      failure.kind = FailureKind::kShapeTooLarge;
      failure.message = err;
    }
  }
  list.init(w);
  walls.init(w, patch.ready());
  // The rough floor replaces the plane (the layer's tops are at z = 0): a grain between two fixed
  // spheres sits lower than on the plane, and the plane would hold it up.
  const bool rough_floor = params.floor && params.rough_floor.sphere_radius_m > 0.0;
  if (params.floor && !rough_floor) walls.set(WallContacts::kFloor, floorWall(params));
  if (rough_floor) {
    rough.init(w, params.rough_floor, params.grain_floor);
    stats.fixed_grains = static_cast<std::int64_t>(rough.lattice().sites().size());
  }
  if (params.tube_radius_m > 0.0) walls.set(WallContacts::kTube, tubeWall(params));
  if (params.track_energy) energy.resize(n);
  sleep.init(w, params.sleep_speed_m_s, params.sleep_time_s, list.reach());
  updateWorldGeometry(w);
  updateAngularVelocity(w);
  if (patch.ready()) list.setPairsOnly(true, kPatchReachFactor);  // the patch law reads no feature pairs
}

std::array<double, 3> Solver::Impl::elastic() const {
  std::array<double, 3> e = elasticParts(w, store, walls, params.grain_grain, patchState());
  if (rough.present()) {
    const std::array<double, 3> f = rough.elasticParts(w);
    for (int c = 0; c < 3; ++c) e[c] += f[c];
  }
  return e;
}

ContactContext Solver::Impl::context() {
  ContactContext c;
  c.dt = params.dt_s;
  c.max_overlap_rel = params.max_overlap_rel;
  c.threads = threads;
  c.energy = params.track_energy;
  c.asleep = sleep.asleepFlags();
  c.wake = sleep.wakeFlags();
  c.speed = sleep.speeds();
  c.sleep_speed = sleep.threshold();
  c.capture = capture;
  c.patch = patch.ready() ? &patch : nullptr;
  return c;
}

void Solver::Impl::fail(const FailureNote& note, bool during_step) {
  if (failure.failed || !note.any()) return;
  failure.failed = true;
  failure.kind = note.kind;
  failure.step = stats.steps + (during_step ? 1 : 0);
  failure.grain = note.grain;
  failure.other = note.other;
  std::ostringstream os;
  os << "step " << failure.step << " (t = " << (during_step ? time + params.dt_s : time) << " s), grain "
     << note.grain;
  if (note.other >= 0) os << " and grain " << note.other;
  os << ": " << note.message;
  failure.message = os.str();
}

bool Solver::Impl::integrationBlocks(GrainBlocks& b) {
  const int S = store.split;
  if (w.shape != GrainShape::kSphere || S <= 1 || w.size() < kMinParallelItems) return false;
  if (static_cast<int>(store.split_grain.size()) != S + 1 || store.split_grain[S] != w.size()) return false;
  if (static_cast<int>(store.split_busy_s.size()) != S) return false;
  b.grain = store.split_grain.data();
  b.count = S;
  b.busy_s = store.split_busy_s.data();
  return true;
}

bool Solver::Impl::computeForces(double half_dt) {
  const int n = w.size();
  split_timed = false;
  {
    StageTimer t(stats.stage_s[SolverStats::kExternal]);
    const Vec3 g = params.gravity;
    if (!forces_reset)  // else integrateFirstHalf did it in its pass over the grains
      parallelFor(threads, n, [&](long i) {
        w.force[i] = w.mass[i] * g;
        w.torque[i].setZero();
      });
    forces_reset = false;
    if (params.track_energy) energy.clearParts();
    if (capture) capture->clear();
  }
  bool rebuilt = false;
  {
    StageTimer t(stats.stage_s[SolverStats::kBroad]);
    // A full rebuild when asked for (first step, a world edited by hand), else only the grains that
    // moved past half the skin are re-listed (broad/verlet_list.h).
    const bool full = need_rebuild;
    rebuilt = full || (drift_known ? drift_moved : list.needsRebuild(w, params.skin_m, threads));
    drift_known = false;
    if (rebuilt) {
      StageTimer tr(stats.rebuild_s);
      ++stats.rebuilds;
      need_rebuild = false;
      int relisted = w.size();
      if (full)
        list.rebuild(w, params.skin_m, threads);
      else
        relisted = list.rebuildMoved(w, params.skin_m, threads);
      if (relisted < w.size()) ++stats.partial_rebuilds;
      stats.relisted_grains += relisted;
      // The wall candidates first: the sphere split weighs them into its blocks (ContactStore::adopt).
      walls.listCandidates(w, list.xRef(), params.skin_m);
      const ContactMaterial& m = params.grain_grain;
      store.adopt(
          w, list, [&m](double m_eff) { return law::ContactLaw::dampingCoefficient(m, m_eff, 1); }, threads,
          w.shape == GrainShape::kSphere ? &walls.candidates() : nullptr);
      stats.grain_pairs = static_cast<std::int64_t>(store.pairs.size());
      stats.feature_pairs = static_cast<std::int64_t>(store.features.size());
    }
    // The wall candidates are those near a wall at the references: listed above after a re-listing, and
    // again here after a wall was set or removed.
    if (!rebuilt && walls.candidatesStale()) walls.listCandidates(w, list.xRef(), params.skin_m);
  }
  const ContactContext ctx = context();
  if (ctx.patch) {
    StageTimer t(stats.stage_s[SolverStats::kContacts]);
    patch.pose(w, threads);
  }
  GrainEnergy* parts = params.track_energy ? &energy.parts : nullptr;
  FailureNote pair_failure, wall_failure;
  // Spheres on the split (GrainContacts::splits) without a rough floor: each thread adds the walls to its
  // own grains in the contacts' region, once their pair forces are complete; a grain's walls still come
  // after its pairs, floor then tube, so the same bits, and one parallel region fewer a step (the walls'
  // time then counts in the contacts stage). Rejected with the rough floor: its lattice loop is its own.
  const bool split = GrainContacts::splits(w, store, ctx);
  const bool walls_in_pairs = !rough.present() && split;
  if (walls_in_pairs) wall_notes.assign(threads, FailureNote{});
  // And the second half step of the block's grains after their walls (Solver::step asks with half_dt):
  // their forces are then final, nothing is added to them before the kick (the sleep update, which may
  // zero a woken grain's force, and the energy account's power sum come after the second half either
  // way), and no thread reads another block's velocities after the region's barrier (the cross pairs are
  // evaluated before it; after it a thread adds stored sides, its walls and its kicks, its own grains
  // only), so the same operations on the same values: the same bits, one parallel region fewer a step.
  // Thread 0's time in it counts in the integrate stage, not in contacts.
  const bool half_in_pairs = walls_in_pairs && half_dt > 0.0;
  const std::uint8_t* asleep = sleep.asleepFlags();
  double half_s = 0.0;  // thread 0's time in the second half
  auto walls_fn = [&](int t, int lo, int hi) {
    walls.evaluateGrains(w, ctx, parts, lo, hi, wall_notes[t]);
    if (!half_in_pairs) return;
    const Clock::time_point t0 = Clock::now();
    sphereSecondHalf(w, half_dt, asleep, lo, hi);
    if (t == 0) half_s += std::chrono::duration<double>(Clock::now() - t0).count();
  };
  const GrainBlockFn walls_of(walls_fn);
  {
    StageTimer t(stats.stage_s[SolverStats::kContacts]);
    const PairCounts c = pairs.evaluate(w, store, list, params.grain_grain, ctx, parts, pair_failure,
                                        walls_in_pairs ? &walls_of : nullptr);
    pairs.gather(w, store, params.grain_grain, ctx, parts);
    stats.active_contacts = c.active;
    stats.max_springs_per_pair = c.max_springs;
    stats.feature_evals += c.evals;
  }
  stats.stage_s[SolverStats::kContacts] -= half_s;
  stats.stage_s[SolverStats::kIntegrate] += half_s;
  split_timed = split && !rebuilt;
  if (walls_in_pairs) {
    for (const FailureNote& n : wall_notes) wall_failure.merge(n);
  } else {
    StageTimer t(stats.stage_s[SolverStats::kWalls]);
    // The rough floor first: it is the floor, and the serial order is floor, then tube.
    if (rough.present()) stats.floor_site_evals += rough.evaluate(w, ctx, parts, wall_failure);
    walls.evaluate(w, list.reach(), params.skin_m, ctx, parts, wall_failure);
  }
  // The serial loops ran grain pairs before walls: a pair's failure is reported first.
  fail(pair_failure.any() ? pair_failure : wall_failure, true);
  capture = nullptr;
  primed = true;
  return half_in_pairs;
}

Solver::Solver(World& world, const SolverParams& params) : impl_(std::make_unique<Impl>(world, params)) {}
Solver::~Solver() = default;

double Solver::time() const { return impl_->time; }
const SolverParams& Solver::params() const { return impl_->params; }
const SolverStats& Solver::stats() const { return impl_->stats; }
const SolverFailure& Solver::failure() const { return impl_->failure; }
int Solver::threads() const { return impl_->threads; }
void Solver::requestContactCapture(std::vector<ContactRecord>* out) { impl_->capture = out; }
void Solver::invalidateLists() { impl_->need_rebuild = true; }
bool Solver::asleep(int i) const { return impl_->sleep.asleep(i); }

void Solver::wakeAll() {
  Impl& s = *impl_;
  if (!s.sleep.on()) return;
  s.sleep.wakeAll();
  s.stats.asleep = 0;
  s.primed = false;  // the sleepers' forces were not evaluated in full
}

void Solver::removeTube() {
  wakeAll();  // a grain asleep against the tube would hang in the air
  impl_->walls.remove(WallContacts::kTube);
  impl_->primed = false;  // forces must be re-evaluated without the tube
}

const RoughFloorLattice& Solver::roughFloor() const { return impl_->rough.lattice(); }

void Solver::primeForces() {
  if (!impl_->primed && !impl_->failure.failed) impl_->computeForces();
}

bool Solver::step() {
  Impl& s = *impl_;
  if (s.failure.failed) return false;
  if (!s.primed) s.computeForces();
  const double dt = s.params.dt_s;
  // Spheres on the split: both half steps on the contact blocks (GrainBlocks), the second one inside the
  // contacts' region where it may be (computeForces), each block timed for the split's balance.
  GrainBlocks blocks;
  const bool first_on_split = s.integrationBlocks(blocks);
  {
    StageTimer t(s.stats.stage_s[SolverStats::kIntegrate]);
    // Spheres: the first half resets the forces in its pass (one pass over the grains fewer).
    const bool fold = s.w.shape == GrainShape::kSphere;
    // Spheres on more than one thread: the list's rebuild test in the drift's pass too (DriftTest), when
    // the list is current (need_rebuild rebuilds anyway; x_ref may not match a world edited by hand). On
    // one thread the separate pass (VerletList::needsRebuild, which stops at the first grain past) costs
    // fewer instructions than a test per grain in the drift, and there is no region to save.
    const double half = 0.5 * s.params.skin_m;
    DriftTest drift{s.list.xRef().data(), half * half};
    const bool test = fold && s.threads > 1 && !s.need_rebuild &&
                      s.list.xRef().size() == static_cast<std::size_t>(s.w.size());
    integrateFirstHalf(s.w, dt, s.sleep.asleepFlags(), s.threads, fold ? &s.params.gravity : nullptr,
                       test ? &drift : nullptr, first_on_split ? &blocks : nullptr);
    s.forces_reset = fold;
    s.drift_known = test;
    s.drift_moved = drift.moved;
  }
  const bool second_done = s.computeForces(dt);
  {
    StageTimer t(s.stats.stage_s[SolverStats::kIntegrate]);
    bool second_on_split = second_done;
    if (!second_done) {
      second_on_split = s.integrationBlocks(blocks);  // a re-listing may have moved the blocks
      integrateSecondHalf(s.w, dt, s.sleep.asleepFlags(), s.threads, second_on_split ? &blocks : nullptr);
    }
    if (s.store.noteSplitStep(first_on_split && second_on_split && s.split_timed))
      s.store.rebalance(s.w.x, &s.walls.candidates());
    if (s.sleep.on()) {
      s.stats.asleep = s.sleep.update(s.w, dt, s.energy.started ? &s.energy.work[0] : nullptr, s.stats.wakes);
      s.stats.sleeping_grain_steps += s.stats.asleep;
    }
    if (s.energy.started) {
      s.energy.power_last = dissipativePower(s.w, s.energy.parts);
      for (int c = 0; c < 3; ++c) s.energy.work[c] += dt * s.energy.power_last[c];
    }
  }
  s.time += dt;
  ++s.stats.steps;
  {
    StageTimer t(s.stats.stage_s[SolverStats::kChecks]);
    if ((s.stats.steps & 15) == 0 || s.failure.failed) {
      // On the rough floor the depth counts from the layer's bottom (z = -2 r_f): a polyhedron's corner may
      // dip into a hollow and bring its centre below the tops, and only a centre under the whole layer has
      // gone through it. Rejected: floor_escape_m from z = 0, a fixed depth that a large grain (cm-sized
      // d) resting with a corner in a hollow could reach and so fail a sound run.
      const double escape =
          s.params.floor_escape_m + (s.rough.present() ? 2.0 * s.rough.lattice().sphereRadius() : 0.0);
      s.fail(checkState(s.w, s.params.floor, escape), false);
      if (s.rough.present()) s.fail(s.rough.checkExtent(s.w), false);
    }
  }
  return !s.failure.failed;
}

double Solver::elasticEnergy() const {
  const std::array<double, 3> e = impl_->elastic();
  return e[0] + e[1] + e[2];
}

void Solver::startEnergyAccount() {
  Impl& s = *impl_;
  RUNOUT_ASSERT(s.params.track_energy);
  primeForces();
  s.energy.power_first = dissipativePower(s.w, s.energy.parts);
  s.energy.power_last = s.energy.power_first;
  s.energy.work = {};
  const std::array<double, 3> el = s.elastic();
  s.energy.elastic_t0 = el[1];
  s.energy.elastic_r0 = el[2];
  s.energy.started = true;
}

EnergyBudget Solver::energyBudget() const {
  const Impl& s = *impl_;
  RUNOUT_ASSERT(s.params.track_energy && s.energy.started);
  EnergyBudget b;
  const KineticEnergy ke = kineticEnergy(s.w);
  b.ke_trans = ke.translational;
  b.ke_rot = ke.rotational;
  for (int i = 0; i < s.w.size(); ++i) b.potential -= s.w.mass[i] * s.params.gravity.dot(s.w.x[i]);
  const std::array<double, 3> el = s.elastic();
  b.elastic_normal = el[0];
  b.elastic_tangential = el[1];
  b.elastic_rolling = el[2];
  const std::array<double, 3> d = s.energy.dissipated(el, s.params.dt_s);
  b.dissipated_damping = d[0];
  b.dissipated_friction = d[1];
  b.dissipated_rolling = d[2];
  return b;
}

std::vector<MemoryItem> Solver::memoryUse() const {
  const Impl& m = *impl_;
  const World& w = m.w;
  const ShapeTable& s = w.shapes;
  std::vector<MemoryItem> out;
  addItem(out, "world.grains",
          HeapBytes{}.add(w.mass, w.inv_mass, w.inertia, w.radius, w.bound_radius, w.volume, w.x, w.v, w.q,
                          w.L, w.omega, w.rot, w.force, w.torque));
  addItem(out, "world.shapes",
          HeapBytes{}.add(s.vert_begin, s.edge_begin, s.face_begin, s.vert_body, s.edge, s.edge_half_len,
                          s.face_vert_begin, s.face_vert, s.face_normal_body));
  addItem(out, "world.geometry", HeapBytes{}.add(w.vert_world, w.normal_world));
  m.list.memory(out);
  m.store.memory(out);
  m.patch.memory(out);
  m.pairs.memory(out);
  m.walls.memory(out);
  m.rough.memory(out);
  m.sleep.memory(out);
  const GrainEnergy& e = m.energy.parts;
  addItem(out, "energy", HeapBytes{}.add(e.fd, e.td, e.ft, e.tt, e.tr));
  addItem(out, "solver.notes", HeapBytes{}.add(m.wall_notes));
  return out;
}

}  // namespace runout::engine
