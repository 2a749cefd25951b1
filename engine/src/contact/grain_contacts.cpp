// Each touching feature pair is one contact with its own tangential history (docs/engine.md, section 5); the
// force of a grain pair is the plain sum over its touching feature pairs (MechSys' rule), with the damping of
// each spring normalised by the number touching at once (law::ViscousDamping::coefficient).
#include "contact/grain_contacts.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "base/parallel.h"
#include "contact/kernel.h"
#include "contact/overlap_message.h"
#include "contact/patch_contacts.h"
#include "engine/base/assert.h"
#include "narrow/feature_pair.h"
#include "narrow/sphere_gap.h"

namespace runout::engine {
namespace {

using Law = law::ContactLaw;

constexpr double kInf = std::numeric_limits<double>::infinity();

// v rounded down to float (a clear bound, ContactStore::feat_clear, may only shrink): less 2^-22 of itself,
// which is more than the rounding to float can add back (2^-24), and 1e-30 for the subnormals; +inf (a pair
// without features) is held at 1e30.
inline float floatBelow(double v) {
  const double c = std::min(v, 1e30);
  return static_cast<float>(c - (std::abs(c) * 0x1p-22 + 1e-30));
}

// A pair whose grains both sleep is frozen together: not evaluated, its springs keep their state (unless a
// capture wants every contact).
inline bool bothAsleep(const ContactContext& c, int a, int b) {
  return c.asleep && !c.capture && (c.asleep[a] & c.asleep[b]) != 0;
}

void sphereOverlapFailure(FailureNote& note, std::int64_t order, const World& w, int a, int b,
                          const ContactGap& gap, double limit, const ContactMaterial& m, const Body& A,
                          const Body& B) {
  const double m_eff = w.mass[a] * w.mass[b] / (w.mass[a] + w.mass[b]);
  FailureNote n;
  n.order = order;
  n.kind = FailureKind::kGrainOverlap;
  n.grain = a;
  n.other = b;
  n.message = overlapMessage(kGrainOverlapHint, gap.overlap, limit, approachSpeed(gap, A, &B, w.radius[a]),
                             m_eff, m.k_n);
  note.merge(n);
}

// Grain a's side of one pair (force -f_b, torque t_a, rolling torque roll_a) and grain b's side (f_b, t_b,
// -roll_a), in the order gather() adds them for each grain. A side writes only its own grain's arrays, so
// two threads may add the two sides of one pair (the sphere split, ContactStore::split).
inline void applySideA(World& w, int a, int b, const Vec3& f_b, const Vec3& t_a, const Vec3& roll_a,
                       const PairEnergy* pe, bool rolling, const ContactContext& ctx, GrainEnergy* energy) {
  w.force[a] -= f_b;
  w.torque[a] += t_a;
  if (rolling) w.torque[a] += roll_a;
  if (ctx.asleep) {  // a sleeping grain touched by a moving one wakes next step
    if (ctx.asleep[a] && !ctx.asleep[b] && ctx.speed[b] > ctx.sleep_speed) ctx.wake[a] = 1;
  }
  if (energy && pe) {
    energy->fd[a] -= pe->fd_b;
    energy->td[a] += pe->td_a;
    energy->ft[a] -= pe->ft_b;
    energy->tt[a] += pe->tt_a;
    if (rolling) energy->tr[a] += roll_a;
  }
}

inline void applySideB(World& w, int a, int b, const Vec3& f_b, const Vec3& t_b, const Vec3& roll_a,
                       const PairEnergy* pe, bool rolling, const ContactContext& ctx, GrainEnergy* energy) {
  w.force[b] += f_b;
  w.torque[b] += t_b;
  if (rolling) w.torque[b] -= roll_a;
  if (ctx.asleep) {
    if (ctx.asleep[b] && !ctx.asleep[a] && ctx.speed[a] > ctx.sleep_speed) ctx.wake[b] = 1;
  }
  if (energy && pe) {
    energy->fd[b] += pe->fd_b;
    energy->td[b] += pe->td_b;
    energy->ft[b] += pe->ft_b;
    energy->tt[b] += pe->tt_b;
    if (rolling) energy->tr[b] -= roll_a;
  }
}

// One pair's forces onto its two grains. Used when there are no per-pair slots (one thread:
// ContactStore::slots), where the pairs are visited in list order, so every grain receives the same
// additions in the same order as from gather(): the same bits (test_solver_threads).
inline void applyPair(World& w, const GrainPair& p, const PairForce& pf, const PairEnergy* pe, bool rolling,
                      const ContactContext& ctx, GrainEnergy* energy) {
  applySideA(w, p.a, p.b, pf.f_b, pf.t_a, pf.roll_a, pe, rolling, ctx, energy);
  applySideB(w, p.a, p.b, pf.f_b, pf.t_b, pf.roll_a, pe, rolling, ctx, energy);
}

// The patch law's pairs [k_lo, k_hi) (one manifold per grain pair, contact/patch_contacts.h): the d0 skip of
// the polyhedral loop on the list's d0_min, then PatchContacts::pair. `direct` (no slots): each touching
// pair is applied to its grains at once, in list order. Rejected: the polyhedral loop with a branch for it,
// which read a GrainPair (96 B a pair, 56 for a PatchPair: ContactStore::patch_pairs).
PairCounts patchBlock(World& w, ContactStore& store, const VerletList& list, const ContactMaterial& m,
                      const ContactContext& ctx, GrainEnergy* energy, long k_lo, long k_hi, bool direct,
                      FailureNote& note) {
  std::int64_t active = 0, max_springs = 0, evals = 0;
  const ListedPair* lp = list.pairs().data();
  for (long k = k_lo; k < k_hi; ++k) {
    PatchPair& p = store.patch_pairs[k];
    const int a = p.a, b = p.b;
    store.active[k] = 0;
    if (bothAsleep(ctx, a, b)) continue;
    const double r_sum = w.radius[a] + w.radius[b];
    // Features d0 apart when the pair was listed are now at least d0 - |dx_a - dx_b - dx0| - rot_a - rot_b
    // apart (VerletList::pairDx0); a face patch can touch at core distances up to r_sum / cos(kPatchAngleTol
    // / 2) (its overlap is measured along the bisector of faces up to kPatchAngleTol apart; patch-contacts.md
    // 4).
    const double reach = r_sum * kPatchReachFactor;
    const double slack =
        reach + (list.dx()[a] - list.dx()[b] - list.pairDx0()[k]).norm() + list.rot()[a] + list.rot()[b];
    if (!p.touching && lp[k].d0_min >= slack) continue;
    PairForce local;
    PairForce& pf = direct ? local : store.force[k];
    PairEnergy* pe = ctx.energy ? &store.energy[k] : nullptr;
    const double limit = ctx.max_overlap_rel * r_sum;
    const PatchContacts::PairResult r = ctx.patch->pair(w, k, p, m, ctx, limit, pf, pe);
    ++evals;
    if (!r.ok) {
      const Body A{w.x[a], w.v[a], w.omega[a]};
      const Body B{w.x[b], w.v[b], w.omega[b]};
      sphereOverlapFailure(note, k, w, a, b, r.failed, limit, m, A, B);
      continue;
    }
    if (!r.touching) continue;
    active += r.points;
    max_springs = std::max<std::int64_t>(max_springs, r.points);
    store.active[k] = 1;
    if (direct) {
      applySideA(w, a, b, pf.f_b, pf.t_a, pf.roll_a, pe, false, ctx, energy);
      applySideB(w, a, b, pf.f_b, pf.t_b, pf.roll_a, pe, false, ctx, energy);
    }
  }
  return {active, max_springs, evals};
}

// A sphere pair that touches (sphereBlock's rare branch): out of line, so that the loop over the pairs
// that do not touch keeps its pointers in registers (spilled and reloaded for every pair while this was
// inlined: about 4 instructions of its ~38, callgrind). The same operations in the same order: the same bits.
// a_slot null: both sides applied at once; else b's side at once and a's into *a_slot (a cross pair of the
// sphere split, evaluated by b's thread).
[[gnu::noinline]] void sphereTouching(World& w, ContactStore& store, const ContactMaterial& m,
                                      const ContactContext& ctx, GrainEnergy* energy, SideForce* a_slot,
                                      bool rolling, long k, const ContactGap& gap, FailureNote& note) {
  GrainPair& p = store.pairs[k];
  const int a = p.a, b = p.b;
  const double dt = ctx.dt;
  const double r_sum = p.rSum();
  const double* radius = w.radius.data();
  std::uint8_t* act = store.active.data();
  const bool first = !p.touching;
  p.touching = true;
  const Body A{w.x[a], w.v[a], w.omega[a]};
  const Body B{w.x[b], w.v[b], w.omega[b]};
  // Spheres: of r_A + r_B, half the polyhedral limit (the cores are points).
  const double limit = ctx.max_overlap_rel * 0.5 * r_sum;
  const KernelResult r = contactKernel(gap, A, &B, {m, p.g_n, dt, limit, radius[a], first}, p.xi);
  if (!r.ok) {
    sphereOverlapFailure(note, k, w, a, b, gap, limit, m, A, B);
    return;
  }
  PairForce pf;
  const Vec3& f = r.force.f;
  pf.f_b = f;
  pf.t_b = r.rb.cross(f);
  pf.t_a = -r.ra.cross(f);
  if (rolling) {
    const double r_eff = radius[a] * radius[b] / r_sum;
    pf.roll_a = Law::rolling(m, r_eff, r.force.fn, w.omega[a] - w.omega[b], dt, p.roll);
  }
  if (ctx.energy) {
    const Vec3 fd = (r.force.fn - r.force.fn_elastic) * r.g.n;
    PairEnergy& e = store.energy[k];
    e.fd_b = fd;
    e.td_a = -r.ra.cross(fd);
    e.td_b = r.rb.cross(fd);
    e.ft_b = r.force.ft;
    e.tt_a = -r.ra.cross(r.force.ft);
    e.tt_b = r.rb.cross(r.force.ft);
  }
  if (ctx.capture) ctx.capture->push_back({a, b, r.g.point, -f, r.g.overlap});
  act[k] = 1;
  const PairEnergy* pe = ctx.energy ? &store.energy[k] : nullptr;
  if (!a_slot) {
    applyPair(w, p, pf, pe, rolling, ctx, energy);
    return;
  }
  applySideB(w, a, b, pf.f_b, pf.t_b, pf.roll_a, pe, rolling, ctx, energy);
  a_slot->f_b = pf.f_b;
  a_slot->t_a = pf.t_a;
  if (rolling) a_slot->roll_a = pf.roll_a;  // else never read (and never set)
}

// One sphere pair k (sphereBlock's body): the gap test first, reading only the two centres and r_a + r_b;
// the rest in sphereTouching. Returns whether it touches. a_slot as for sphereTouching.
[[gnu::always_inline]] inline bool spherePair(World& w, ContactStore& store, const ContactMaterial& m,
                                              const ContactContext& ctx, GrainEnergy* energy,
                                              SideForce* a_slot, bool rolling, const Vec3* x,
                                              GrainPair* pairs, std::uint8_t* act, const std::uint8_t* asleep,
                                              long k, FailureNote& note) {
  GrainPair& p = pairs[k];
  const int a = p.a, b = p.b;
  act[k] = 0;
  if (asleep && (asleep[a] & asleep[b]) != 0) return false;
  const double r_sum = p.rSum();
  Vec3 n;
  double overlap;
  if (!sphereGap(x[a], x[b], r_sum, n, overlap)) [[likely]] {
    if (p.touching) {
      p.xi.setZero();
      p.roll.setZero();
      p.touching = false;
    }
    return false;
  }
  sphereTouching(w, store, m, ctx, energy, a_slot, rolling, k, {n, overlap, x[a], 1.0}, note);
  return true;
}

// The sphere pairs k_lo .. k_hi - 1, each applied to both grains at once (the sphere branch of
// GrainContacts::evaluate): on one thread every pair; with the split (Split), one block's pairs with b below
// b_end, its cross pairs being evaluated by b's thread. A function of its own so the loop is only what a
// sphere pair needs: most listed pairs do not touch (about 15 % do in the example column), so the gap test
// comes first and reads only the two centres and radii; the bodies, the force and the apply are touched
// only by a pair that touches. Rejected: keeping it in the shared loop, where every pair paid the
// polyhedral set-up and an out-of-line apply guard. The same operations in the same order as the shared
// loop had: the same bits (test_engine's hashes). A template, so the one-thread loop has no b_end test.
// Out of line: inlined into GrainContacts::evaluate's region body, the one-thread loop took ~1 instruction
// a pair more once the split's fused step was added there (callgrind, runout_bench --model sphere --steps
// 3000 --repeat 1: 756.67e6 Ir against main's 748.37e6); out of line 740.99e6 (sphere-threads3).
template <bool Split>
[[gnu::noinline]] std::int64_t sphereBlock(World& w, ContactStore& store, const ContactMaterial& m,
                                           const ContactContext& ctx, GrainEnergy* energy, bool rolling,
                                           long k_lo, long k_hi, int b_end, FailureNote& note) {
  std::int64_t active = 0;
  const Vec3* x = w.x.data();
  GrainPair* pairs = store.pairs.data();
  std::uint8_t* act = store.active.data();
  // bothAsleep's test with its pointers in a local (the stores to act[] may alias ctx, which was read
  // again for every pair), and the gap in locals until the pair touches (a ContactGap's default weight
  // was stored for every pair): about 4 instructions of the ~55 a pair that does not touch costs.
  const std::uint8_t* const asleep = ctx.capture ? nullptr : ctx.asleep;
  for (long k = k_lo; k < k_hi; ++k) {
    if (Split && pairs[k].b >= b_end) continue;  // a cross pair: b's thread has it
    if (spherePair(w, store, m, ctx, energy, nullptr, rolling, x, pairs, act, asleep, k, note)) ++active;
  }
  return active;
}

// The sphere split on its threads (ContactStore::split, more than one thread). Block u's thread: (0) with
// `before`, the block's first half, posted in before_done; (1) its incoming cross pairs (b in u, a in an
// earlier block), in list order, once the earlier blocks' first halves are posted: b's side added at once,
// a's into the pair's SideForce; posted in cross_done; (2) its own pairs with b in u, in list order, both
// sides at once; (3) once every later block has posted cross_done (their sides for u's grains are written,
// and they no longer read u's grains, which the second half in `after` changes), a's side of its outgoing
// cross pairs (a in u), in list order, then `after`. For a grain i of block u the list order of its pairs is
// exactly that: the pairs (a', i) with a' before u come first in a list sorted by (a, b), then the pairs
// inside u in list order, and the pairs (i, b) with b after u last (b is sorted within a), so every grain
// gets the additions of the one-thread loop in its order: the same bits. No thread reads another block's
// grains but in (1), and no thread writes them: the two waits order every read after the writes it needs.
// A team smaller than store.split (the runtime may give fewer threads) takes blocks u = t, t + T, ..: still
// one owner each, and every wait is for a phase that its poster reaches without waiting on a later one (all
// its (0) first, then (1) and (2) block by block, then (3)), so no cycle.
// Rejected: per-pair slots and a gather over every grain's incidence (the polyhedra's path, and the
// spheres' before): for a sphere pair, ~38 instructions when apart, the slot, the incidence and the
// gather cost more than the pair itself, and two threads ran slower than one (docs/engine.md 17). A barrier
// between (2) and (3) (sphere-threads, sphere-threads2): every thread then waited for the slowest one's
// pairs, the first block's (the touching pairs at the pile's bottom) while the last block's thread had its
// walls and second half left: 3 to 8 us a step of ~70 (docs/engine.md 17, "Sphere threads 3").
std::int64_t sphereSplit(World& w, ContactStore& store, const ContactMaterial& m, const ContactContext& ctx,
                         GrainEnergy* energy, bool rolling, int t, int T, FailureNote& note,
                         const GrainBlockFn* after, const GrainBlockFn* before, BlockFlags& before_done,
                         BlockFlags& cross_done, std::uint64_t gen) {
  std::int64_t active = 0;
  const int S = store.split;
  const Vec3* x = w.x.data();
  GrainPair* pairs = store.pairs.data();
  std::uint8_t* act = store.active.data();
  SideForce* slot = store.cross_force.data();
  const int* cross = store.cross.data();
  const std::uint8_t* const asleep = ctx.capture ? nullptr : ctx.asleep;
  double* const busy = store.split_busy_s.data();  // each block's time, for the next split's balance
  using Clock = std::chrono::steady_clock;
  if (before)
    for (int u = t; u < S; u += T) {
      const Clock::time_point t0 = Clock::now();
      (*before)(t, store.split_grain[u], store.split_grain[u + 1]);
      before_done.post(u, gen);
      busy[u] += std::chrono::duration<double>(Clock::now() - t0).count();
    }
  for (int u = t; u < S; u += T) {
    if (before)
      for (int v = 0; v < u; ++v)
        if (store.cross_in_begin[u + 1] > store.cross_in_begin[u]) before_done.wait(v, gen);
    const Clock::time_point t0 = Clock::now();
    for (int e = store.cross_in_begin[u]; e < store.cross_in_begin[u + 1]; ++e) {
      const int j = store.cross_in[e];
      if (spherePair(w, store, m, ctx, energy, slot + j, rolling, x, pairs, act, asleep, cross[j], note))
        ++active;
    }
    cross_done.post(u, gen);
    active += sphereBlock<true>(w, store, m, ctx, energy, rolling, store.split_pair[u],
                                store.split_pair[u + 1], store.split_grain[u + 1], note);
    busy[u] += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  for (int u = t; u < S; u += T) {
    for (int v = u + 1; v < S; ++v) cross_done.wait(v, gen);
    const Clock::time_point t0 = Clock::now();
    for (int j = store.cross_out[u]; j < store.cross_out[u + 1]; ++j) {
      const int k = cross[j];
      if (!act[k]) continue;
      const SideForce& sf = slot[j];
      applySideA(w, pairs[k].a, pairs[k].b, sf.f_b, sf.t_a, sf.roll_a,
                 ctx.energy ? &store.energy[k] : nullptr, rolling, ctx, energy);
    }
    if (after) (*after)(t, store.split_grain[u], store.split_grain[u + 1]);  // block u's forces are complete
    busy[u] += std::chrono::duration<double>(Clock::now() - t0).count();
  }
  return active;
}

}  // namespace

PairCounts GrainContacts::evaluate(World& w, ContactStore& store, const VerletList& list,
                                   const ContactMaterial& m, const ContactContext& ctx, GrainEnergy* energy,
                                   FailureNote& failure, const GrainBlockFn* after,
                                   const GrainBlockFn* before) {
  const long np = store.pairCount();
  // Without slots (one thread) the pairs are applied to their grains as they are evaluated, serially.
  const bool direct = !store.slots;
  const bool sphere = w.shape == GrainShape::kSphere;
  // Spheres: the split on store.split threads (each its blocks), else one thread in list order.
  const bool split = splits(w, store, ctx);
  const int nt = split ? store.split : ctx.capture || direct ? 1 : loopThreads(ctx.threads, np);
  touch_.resize(nt);
  notes_.assign(nt, FailureNote{});
  const bool rolling = sphere && Law::RollingSlot::active(m);
  const double dt = ctx.dt;
  if (ctx.energy) store.energy.resize(np);
  if (ctx.patch) {
    ctx.patch->pair_energy.assign(np, 0.0);  // pairs not evaluated store none
    ctx.patch->face_cache.resize(np);        // entries are checked against their pair before use
  }
  counts_.assign(nt, PairCounts{});
  RUNOUT_ASSERT(!before || split);
  const std::uint64_t gen = ++gen_;
  if (split) {
    before_done_.resize(store.split);
    cross_done_.resize(store.split);
  }
  // The clear bounds (ContactStore::pair_path) need each feature_sum loop's motion since the previous one:
  // a loop of another kind in between, or no previous loop, and the bounds are forgotten (and this loop's
  // motion is zero: nothing is skipped by a bound set before it).
  const bool track = !sphere && !ctx.patch;
  const int n = w.size();
  bool moved = false;  // step_dx_, step_rot_ to be computed in the region (else zero)
  if (!track) {
    tracking_ = false;
  } else if (!tracking_ || static_cast<int>(prev_x_.size()) != n ||
             static_cast<int>(list.reach().size()) != n || store.pair_path.size() != store.pairs.size()) {
    prev_x_ = w.x;
    prev_q_ = w.q;
    step_dx_.assign(n, Vec3::Zero());
    step_rot_.assign(n, 0.0);
    store.forgetClear();
    tracking_ = true;
  } else {
    moved = true;
  }
  parallelRun(nt, [&](int t, int T) {
    std::vector<Touch>& touch = touch_[t];
    FailureNote& note = notes_[t];
    std::int64_t active = 0, max_springs = 0, evals = 0;
    const ShapeTable& s = w.shapes;
    const Vec3* vw = w.vert_world.data();
    const Vec3* nw = w.normal_world.data();
    const auto [k_lo, k_hi] = blockOf(np, t, T);
    if (moved) {  // each grain's motion since the last loop, in this region (a barrier, not a second one)
      const double* reach = list.reach().data();
      const auto [g_lo, g_hi] = blockOf(n, t, T);
      for (long i = g_lo; i < g_hi; ++i) {
        step_dx_[i] = w.x[i] - prev_x_[i];
        const Quat& q = w.q[i];
        const Quat& q0 = prev_q_[i];
        const double sign = q.dot(q0) < 0.0 ? -1.0 : 1.0;  // the chord bound of VerletList::needsRebuild
        step_rot_[i] = 2.0 * reach[i] * std::sqrt((q.coeffs() - sign * q0.coeffs()).squaredNorm());
        prev_x_[i] = w.x[i];
        prev_q_[i] = q;
      }
      threadBarrier();
    }
    const Vec3* step_dx = step_dx_.data();
    const double* step_rot = step_rot_.data();
    if (sphere) {
      counts_[t] = {split ? sphereSplit(w, store, m, ctx, energy, rolling, t, T, note, after, before,
                                        before_done_, cross_done_, gen)
                          : sphereBlock<false>(w, store, m, ctx, energy, rolling, 0, np, 0, note),
                    0, 0};
      return;
    }
    if (ctx.patch) {
      counts_[t] = patchBlock(w, store, list, m, ctx, energy, k_lo, k_hi, direct, note);
      return;
    }
    for (long k = k_lo; k < k_hi; ++k) {
      GrainPair& p = store.pairs[k];
      const int a = p.a, b = p.b;
      store.active[k] = 0;
      // The pair's motion bound, before any skip: every loop must add its step (ContactStore::pair_path).
      // Rounded up: each step's bound by 1e-12 of itself (the norms' few ulps) and the sum by 2^-49 of it
      // (at least 4 ulps, more than its rounding can lose), about 1e-9 of the path over 10^6 steps.
      double path = 0.0;
      if (track) {
        const double step = (step_dx[a] - step_dx[b]).norm() + step_rot[a] + step_rot[b];
        path = store.pair_path[k];
        path += step * (1.0 + 1e-12) + path * 0x1p-49;
        store.pair_path[k] = path;
      }
      if (bothAsleep(ctx, a, b)) continue;
      const double r_sum = w.radius[a] + w.radius[b];
      const Body A{w.x[a], w.v[a], w.omega[a]};
      const Body B{w.x[b], w.v[b], w.omega[b]};
      PairForce local;
      PairForce& pf = direct ? local : store.force[k];
      // Without slots, whatever path below marks the pair active (and fills pf) has it applied when the
      // iteration ends, by every exit (`continue` included): a contact path added later cannot forget it.
      // Rejected: a call before each `continue`, which a new path could miss and lose its forces silently.
      struct ApplyAtEnd {
        bool on;
        const long k;
        World& w;
        const ContactStore& store;
        const PairForce& pf;
        bool rolling;
        const ContactContext& ctx;
        GrainEnergy* energy;
        ~ApplyAtEnd() {
          if (on && store.active[k])
            applyPair(w, store.pairs[k], pf, ctx.energy ? &store.energy[k] : nullptr, rolling, ctx, energy);
        }
      } apply_at_end{direct, k, w, store, pf, rolling, ctx, energy};
      // Polyhedra. Features d0 apart when the pair was listed are now at least
      // d0 - |dx_a - dx_b - dx0| - rot_a - rot_b apart (VerletList::pairDx0): the relative motion since the
      // listing bounds the change, so a column falling as a block does not widen the window. (The patch
      // law's pairs: patchBlock.)
      const double slack =
          r_sum + (list.dx()[a] - list.dx()[b] - list.pairDx0()[k]).norm() + list.rot()[a] + list.rot()[b];
      if (!p.touching && p.d0_min >= slack) continue;
      if (track && !p.touching && static_cast<double>(store.pair_clear[k]) > path) continue;
      // Pass 1: closest points of every listed feature pair that may touch; count the touching ones.
      // By blocks of kFeatureBlock feature pairs (ContactStore::block_d0 has the argument): a block at
      // least `slack` away whose features touched nothing at the last step is passed over whole; the
      // others go feature by feature as before, in list order (the touch order, hence the sums, unchanged).
      // Then the clear bounds (ContactStore::pair_path): a block or feature whose bound is above the path is
      // apart, as its evaluation would find. `margin` covers the round-off of the distances, of the world
      // vertices (1e-16 of the coordinates) and of the sums here, with a factor 1e3 or more to spare.
      touch.clear();
      const double r2 = r_sum * r_sum;
      const double margin = 1e-9 * r_sum + 1e-12 * (path + slack) +
                            1e-13 * (w.x[a].cwiseAbs().maxCoeff() + w.x[b].cwiseAbs().maxCoeff());
      const double shift = path - slack - margin;  // a d0 bound moved into the path frame: d0 + shift
      const double apart = path - r_sum - margin;  // a distance bound lb measured now: lb (1 - 1e-12) + apart
      double pair_lo = kInf;
      int blk = p.block_begin;
      for (int f0 = p.begin; f0 < p.end; f0 += ContactStore::kFeatureBlock, ++blk) {
        const int f1 = std::min(f0 + ContactStore::kFeatureBlock, p.end);
        const bool by_d0 = store.block_d0[blk] >= slack;
        const double blk_clear = static_cast<double>(store.block_clear[blk]);
        if (by_d0 || blk_clear > path) {
          if (store.block_touch[blk]) {  // by d0 only: a block clear by its bound touched nothing
            for (int f = f0; f < f1; ++f)
              if (store.feat_touch[f]) {
                store.features[f].xi.setZero();
                store.feat_touch[f] = 0;
              }
            store.block_touch[blk] = 0;
          }
          pair_lo = std::min(pair_lo, by_d0 ? std::max(store.block_d0[blk] + shift, blk_clear) : blk_clear);
          continue;
        }
        std::uint8_t any = 0;  // the block's new OR of feat_touch: only a touching feature sets its flag
        double blk_lo = kInf;  // the block's new clear bound
        for (int f = f0; f < f1; ++f) {
          if (store.feat_d0[f] >= slack) {
            if (store.feat_touch[f]) {
              store.features[f].xi.setZero();
              store.feat_touch[f] = 0;
            }
            blk_lo = std::min(blk_lo, store.feat_d0[f] + shift);
            continue;
          }
          // Clear by its bound: evaluated apart since, so its flag and history are zero already (a touching
          // evaluation leaves a bound at or below the path of then, which never exceeds the path again).
          const double clear = static_cast<double>(store.feat_clear[f]);
          if (clear > path) {
            blk_lo = std::min(blk_lo, clear);
            continue;
          }
          const auto [fa, fb] = store.feat_ref[f];
          ++evals;
          Vec3 ca, cb;
          double lower;
          bool parallel = false;
          const bool may_touch =
              featureClosestPoints(s, vw, nw, store.feat_type[f], fa, fb, r_sum, ca, cb, lower, parallel);
          if (!may_touch) {
            if (store.feat_touch[f]) {
              store.features[f].xi.setZero();
              store.feat_touch[f] = 0;
            }
            const double c = lower * (1.0 - 1e-12) + apart;
            store.feat_clear[f] = floatBelow(c);
            blk_lo = std::min(blk_lo, c);
            continue;
          }
          const double d2 = (cb - ca).squaredNorm();
          if (d2 < r2) {
            touch.push_back({f, ca, cb, d2, store.feat_touch[f] == 0});
            store.feat_touch[f] = 1;
            any = 1;
            blk_lo = -kInf;  // its feat_clear is at most the path of its last evaluation: left as it is
          } else {
            if (store.feat_touch[f]) {
              store.features[f].xi.setZero();
              store.feat_touch[f] = 0;
            }
            // Near-parallel edges took the middle of their overlap, which may be farther than the edges
            // are: their bound is segmentDistanceLowerBound's (the lists' d0, docs/engine.md 3).
            double lb;
            if (parallel) {
              const auto& e1 = s.edge[fa];
              const auto& e2 = s.edge[fb];
              lb = segmentDistanceLowerBound(vw[e1[0]], vw[e1[1]], vw[e2[0]], vw[e2[1]], ca, cb);
            } else {
              lb = std::sqrt(d2);
            }
            const double c = lb * (1.0 - 1e-12) + apart;
            store.feat_clear[f] = floatBelow(c);
            blk_lo = std::min(blk_lo, c);
          }
        }
        store.block_touch[blk] = any;
        store.block_clear[blk] = floatBelow(blk_lo);
        pair_lo = std::min(pair_lo, blk_lo);
      }
      store.pair_clear[k] = floatBelow(pair_lo);
      const int springs = static_cast<int>(touch.size());
      p.touching = springs > 0;
      if (springs == 0) continue;
      active += springs;
      max_springs = std::max<std::int64_t>(max_springs, springs);
      // Pass 2: forces.
      const double g_n = Law::dampingCoefficient(m, p.m_eff, springs);
      const double limit = ctx.max_overlap_rel * r_sum;
      Vec3 fb_sum = Vec3::Zero(), ta_sum = Vec3::Zero(), tb_sum = Vec3::Zero();
      PairEnergy e{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
      bool ok = true;
      for (const Touch& tc : touch) {
        const double dist = std::sqrt(tc.dist2);
        if (dist < 1e-9 * r_sum) {
          FailureNote n;
          n.order = k;
          n.kind = FailureKind::kCoresTouch;
          n.grain = a;
          n.other = b;
          n.message = kCoresTouchHint;
          note.merge(n);
          ok = false;
          break;
        }
        ContactGap gap;
        gap.n = (tc.cb - tc.ca) / dist;
        gap.overlap = r_sum - dist;
        gap.base = tc.ca;
        const KernelResult r = contactKernel(gap, A, &B, {m, g_n, dt, limit, w.radius[a], tc.first},
                                             store.features[tc.feature].xi);
        if (!r.ok) {
          sphereOverlapFailure(note, k, w, a, b, gap, limit, m, A, B);
          ok = false;
          break;
        }
        const Vec3& f = r.force.f;
        fb_sum += f;
        tb_sum += r.rb.cross(f);
        ta_sum -= r.ra.cross(f);
        if (ctx.energy) {
          const Vec3 fd = (r.force.fn - r.force.fn_elastic) * r.g.n;
          e.fd_b += fd;
          e.td_b += r.rb.cross(fd);
          e.td_a -= r.ra.cross(fd);
          e.ft_b += r.force.ft;
          e.tt_b += r.rb.cross(r.force.ft);
          e.tt_a -= r.ra.cross(r.force.ft);
        }
        if (ctx.capture) ctx.capture->push_back({a, b, r.g.point, -f, r.g.overlap});
      }
      if (!ok) continue;
      pf.f_b = fb_sum;
      pf.t_a = ta_sum;
      pf.t_b = tb_sum;
      if (ctx.energy) store.energy[k] = e;
      store.active[k] = 1;
    }
    counts_[t] = {active, max_springs, evals};
  });
  // Integer counters: their sum and maximum do not depend on the split.
  PairCounts c;
  for (const PairCounts& x : counts_) {
    c.active += x.active;
    c.max_springs = std::max(c.max_springs, x.max_springs);
    c.evals += x.evals;
  }
  for (const FailureNote& n : notes_) failure.merge(n);
  if (sphere) c.max_springs = c.active > 0 ? 1 : 0;
  return c;
}

bool GrainContacts::splits(const World& w, const ContactStore& store, const ContactContext& ctx) {
  const long np = static_cast<long>(store.pairs.size());
  return w.shape == GrainShape::kSphere && store.split > 1 && !ctx.capture &&
         loopThreads(store.split, np) > 1;
}

void GrainContacts::gather(World& w, const ContactStore& store, const ContactMaterial& m,
                           const ContactContext& ctx, GrainEnergy* energy) const {
  if (!store.slots) return;  // evaluate() applied every pair already
  const int n = w.size();
  const bool rolling = w.shape == GrainShape::kSphere && Law::RollingSlot::active(m);
  // a - b is a + (-b) exactly in IEEE arithmetic, and a pair's force on a is the exact negative of its
  // force on b, so subtracting f_b here adds the same bits the serial loop added to a.
  parallelFor(ctx.threads, n, [&](long i) {
    Vec3 f = w.force[i];
    Vec3 t = w.torque[i];
    bool pushed = false;
    const bool sleeper = ctx.asleep && ctx.asleep[i];
    for (int e = store.incidence_begin[i]; e < store.incidence_begin[i + 1]; ++e) {
      const int k = store.incidence[e] >> 1;
      if (!store.active[k]) continue;
      const PairForce& pf = store.force[k];
      const bool is_b = (store.incidence[e] & 1) != 0;
      if (!is_b) {
        f -= pf.f_b;
        t += pf.t_a;
        if (rolling) t += pf.roll_a;
      } else {
        f += pf.f_b;
        t += pf.t_b;
        if (rolling) t -= pf.roll_a;
      }
      if (sleeper) {  // a sleeping grain touched by a moving one wakes next step
        const std::array<int, 2> ab = store.pairGrains(k);
        const int j = is_b ? ab[0] : ab[1];
        if (!ctx.asleep[j] && ctx.speed[j] > ctx.sleep_speed) pushed = true;
      }
      if (energy) {
        const PairEnergy& pe = store.energy[k];
        if (!is_b) {
          energy->fd[i] -= pe.fd_b;
          energy->td[i] += pe.td_a;
          energy->ft[i] -= pe.ft_b;
          energy->tt[i] += pe.tt_a;
          if (rolling) energy->tr[i] += pf.roll_a;
        } else {
          energy->fd[i] += pe.fd_b;
          energy->td[i] += pe.td_b;
          energy->ft[i] += pe.ft_b;
          energy->tt[i] += pe.tt_b;
          if (rolling) energy->tr[i] -= pf.roll_a;
        }
      }
    }
    w.force[i] = f;
    w.torque[i] = t;
    if (pushed) ctx.wake[i] = 1;
  });
}

}  // namespace runout::engine
