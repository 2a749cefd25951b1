// Grain-grain contacts of one force evaluation, in two phases. evaluate(): every listed grain pair, in
// parallel, through the one kernel (contact/kernel.h), into its own slot of ContactStore::force (pair k
// writes slot k, nothing else). gather(): every grain, in parallel, sums the slots of its pairs in list
// order onto its force and torque. The sum order is fixed by the list, not by the threads, so the result
// is bitwise the same on any thread count (docs/engine.md "Threads").
#pragma once

#include <cstdint>
#include <vector>

#include "base/parallel.h"
#include "broad/verlet_list.h"
#include "contact/contact_context.h"
#include "contact/contact_store.h"
#include "engine/world/world.h"
#include "world/heap_bytes.h"

namespace runout::engine {

/// Counters of one evaluation.
struct PairCounts {
  std::int64_t active = 0;       ///< touching feature pairs / sphere pairs
  std::int64_t max_springs = 0;  ///< most simultaneous feature contacts of one grain pair
  std::int64_t evals = 0;        ///< feature-pair distance evaluations
};

/// Work for the thread `t` that owns grains [lo, hi) once their pair forces are complete (the sphere
/// split): a reference to a callable void(int t, int lo, int hi), which must outlive the call it is passed
/// to. Rejected: std::function, which allocates for a lambda of five references, at every step.
class GrainBlockFn {
 public:
  template <class F>
  explicit GrainBlockFn(F& f)
      : obj_(&f), call_([](void* o, int t, int lo, int hi) { (*static_cast<F*>(o))(t, lo, hi); }) {}
  void operator()(int t, int lo, int hi) const { call_(obj_, t, lo, hi); }

 private:
  void* obj_;
  void (*call_)(void*, int, int, int);
};

class GrainContacts {
 public:
  /// Forces of every listed pair into store.force / store.active (and store.energy when ctx.energy);
  /// without slots (store.slots false: one thread) straight onto w.force / w.torque (and `energy`), in
  /// list order. A guard that fires is noted in `failure` (the first in list order). `after` (null: none):
  /// called inside the region for each grain block once its forces are complete, when splits() (every
  /// grain in exactly one call); else not called. `before` (null: none; only with splits()): called inside
  /// the region for each grain block before any of its grains is read by a pair (the step's first half,
  /// docs/engine.md 15): a block's pairs wait for its own call, the cross pairs coming in for those of the
  /// earlier blocks.
  PairCounts evaluate(World& w, ContactStore& store, const VerletList& list, const ContactMaterial& m,
                      const ContactContext& ctx, GrainEnergy* energy, FailureNote& failure,
                      const GrainBlockFn* after = nullptr, const GrainBlockFn* before = nullptr);

  /// Whether evaluate() runs the sphere split (ContactStore::split) on more than one thread.
  static bool splits(const World& w, const ContactStore& store, const ContactContext& ctx);

  /// Add each grain's pair forces to w.force / w.torque (and to `energy`), in list order; flag sleeping
  /// grains pushed by a moving neighbour in ctx.wake. Nothing to do without slots.
  void gather(World& w, const ContactStore& store, const ContactMaterial& m, const ContactContext& ctx,
              GrainEnergy* energy) const;

  /// Its per-thread scratch (pairs.scratch), for Solver::memoryUse.
  void memory(std::vector<MemoryItem>& out) const {
    addItem(out, "pairs.scratch", HeapBytes{}.add(touch_, notes_, counts_));
  }

 private:
  struct Touch {
    int feature;
    Vec3 ca, cb;
    double dist2;
    bool first;
  };
  std::vector<std::vector<Touch>> touch_;  ///< per thread
  std::vector<FailureNote> notes_;         ///< per thread
  std::vector<PairCounts> counts_;         ///< per thread
  // The sphere split's point-to-point waits (sphereSplit): per block, its `before` call done and its cross
  // pairs coming in done, posted with the evaluation's number gen_.
  BlockFlags before_done_, cross_done_;
  std::uint64_t gen_ = 0;
  // The clear bounds' motion per loop (ContactStore::pair_path): each grain's configuration at the last
  // feature_sum loop, and its translation and rotation bound (2 reach |q - q_prev|) since then. tracking_:
  // the last loop was a feature_sum one over polyhedra (else the store's clear bounds are forgotten first).
  std::vector<Vec3> prev_x_, step_dx_;
  std::vector<Quat> prev_q_;
  std::vector<double> step_rot_;
  bool tracking_ = false;
};

}  // namespace runout::engine
