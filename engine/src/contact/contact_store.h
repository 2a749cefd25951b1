// The contact store: the grain pairs and feature pairs of the current Verlet list with their contact
// histories (tangential xi, rolling theta), the hot arrays the contact loop scans, the per-pair force
// slots the loop writes, and the per-grain incidence the gather reads. adopt() takes a new list from the
// broad phase and moves the histories over by a sorted merge on (grain pair, feature key): no hashing.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "base/release.h"
#include "broad/verlet_list.h"
#include "engine/world/world.h"
#include "narrow/feature_key.h"
#include "world/heap_bytes.h"

namespace runout::engine {

/// A grain pair of the list with its sphere histories (spheres, and polyhedra under the feature sum).
struct GrainPair {
  int a, b;         ///< a < b
  int begin, end;   ///< FeaturePair range (polyhedra)
  Vec3 xi;          ///< spheres: tangential history [m]
  Vec3 roll;        ///< spheres: rolling history [rad]
  bool touching;    ///< some feature touched at the last step (its histories may be non-zero)
  int block_begin;  ///< polyhedra: the pair's first feature block (ContactStore::block_d0)
  double d0_min;    ///< polyhedra: smallest feature distance d0 at the last rebuild [m]; spheres: rSum()
  double m_eff;     ///< m_a m_b / (m_a + m_b) [kg]
  double g_n;       ///< spheres: damping coefficient of the one contact (law::ContactLaw) [kg/s]
  // The patch law's pairs are PatchPairs, with their twist spring's history in fields of their own.
  // Spheres have no feature distance, so d0_min holds r_a + r_b, computed at adopt() from the radii
  // (fixed between re-listings: a world edited by hand goes through Solver::invalidateLists): the gap
  // test of the ~85 % of listed pairs that do not touch reads it from the pair it loads anyway, not the
  // two radii (about 5 instructions of ~40 a pair, callgrind). The same sum of the same doubles: the
  // same bits.
  double rSum() const { return d0_min; }
};

/// A grain pair of a pairs-only list (the patch law, VerletList::setPairsOnly) with its histories, in
/// place of a GrainPair: 56 bytes against 96 (~270 B a Voronoi grain at ~6.7 pairs a grain). The patch law
/// reads no feature range or blocks (begin, end, block_begin) and no sphere damping (g_n); the pair's
/// d0_min is the list's (VerletList::pairs, the same index k) and m_eff is computed where it is used from
/// the two masses, by the expression adopt() stored it with: the same bits. a, b stay, for the history
/// merge at adopt() (the list's old pairs are gone by then) and the gather.
struct PatchPair {
  int a, b;        ///< a < b
  Vec3 xi;         ///< tangential history at the manifold's centroid [m]
  double twist;    ///< law::patchTwist's angle [rad]
  double k_twist;  ///< the stiffness it was stored with [N m/rad]
  bool touching;   ///< the manifold had points at the last evaluation (its histories may be non-zero)
};

/// The reduced mass of grains a and b [kg]: m_a m_b / (m_a + m_b).
inline double reducedMass(const World& w, int a, int b) {
  return w.mass[a] * w.mass[b] / (w.mass[a] + w.mass[b]);
}

/// A feature pair of the list with its tangential history.
struct FeaturePair {
  std::uint64_t key;  ///< (type, local feature a, local feature b), sorted within a grain pair
  int fa, fb;         ///< global feature indices (edge/vertex/face by type)
  Vec3 xi;            ///< tangential history [m]
  double d0;          ///< core feature distance at the last rebuild [m]
};

/// What one grain pair's contacts did to its two grains in the last force evaluation. Written by the
/// contact loop (pair k into slot k only), summed per grain by the gather in a fixed order.
struct PairForce {
  Vec3 f_b;     ///< force on b (a gets -f_b) [N]
  Vec3 t_a;     ///< torque on a from the contact forces [N m]
  Vec3 t_b;     ///< torque on b [N m]
  Vec3 roll_a;  ///< spheres: rolling torque on a (b gets its negative) [N m]
};

/// Grain a's side of a sphere pair across two threads' grain blocks (ContactStore::cross): what grain b's
/// thread computed for a, which a's thread adds after the barrier (GrainContacts::evaluate). 72 bytes: a
/// PairForce less t_b, which b's thread added at once.
struct SideForce {
  Vec3 f_b;     ///< force on b (a gets -f_b) [N]
  Vec3 t_a;     ///< torque on a from the contact force [N m]
  Vec3 roll_a;  ///< rolling torque on a [N m]
};

/// Parts of a pair's force the energy account needs (SolverParams::track_energy only).
struct PairEnergy {
  Vec3 fd_b, td_a, td_b;  ///< dashpot force on b, dashpot torques on a and b
  Vec3 ft_b, tt_a, tt_b;  ///< tangential force on b, tangential torques on a and b
};

class ContactStore {
 public:
  /// Take the new lists of `list`, keeping the histories of the pairs and features that stay listed.
  /// `g_n_of(m_eff)` gives a sphere pair's damping coefficient. `threads` > 1, polyhedra: keep per-pair
  /// force slots and the incidence for a parallel contact loop and gather; spheres: split the grains in
  /// `threads` blocks (split_grain ..); one thread: neither, the contact loop applies each pair to its
  /// grains at once (the same additions in the same order). `wall_grains` (sorted; null: none): the
  /// spheres' wall candidates, whose walls the split's threads add too (their cost places the blocks).
  template <class DampingFn>
  void adopt(const World& w, const VerletList& list, DampingFn g_n_of, int threads,
             const std::vector<int>* wall_grains = nullptr);

  /// Whether force, incidence_begin and incidence are kept (polyhedra on more than one thread).
  bool slots = true;

  // Spheres on more than one thread: the grains in `split` contiguous blocks, block u owned by one thread,
  // the blocks chosen so that the pairs whose a lies in a block (a contiguous range of the list, which is
  // sorted by a) cost about the same (splitBlocks). A pair whose b lies in a's block is applied by that
  // thread at once, as on one thread; a cross pair (b in a later block) is evaluated by b's thread, which
  // adds b's side at once and leaves a's side in a SideForce slot for a's thread to add after a barrier. Why
  // that keeps every grain's sum order that of the list: docs/engine.md section 15. Empty for split <= 1.
  int split = 1;
  std::vector<int> split_grain;  ///< (split + 1) block u: grains [split_grain[u], split_grain[u + 1])
  /// (split + 1) the pairs with a in block u: [split_pair[u], split_pair[u + 1]).
  std::vector<int> split_pair;
  std::vector<int> cross;  ///< the cross pairs in list order; slot j is pair cross[j]
  /// (split + 1) block u's cross pairs as a's block: slots [cross_out[u], cross_out[u + 1]).
  std::vector<int> cross_out;
  /// Block u's cross pairs as b's block, in list order: slots cross_in[cross_in_begin[u] .. [u + 1]).
  std::vector<int> cross_in_begin, cross_in;
  std::vector<SideForce> cross_force;  ///< (cross) a's side of each cross pair
  /// (split) each block's busy time in the step in progress [s], added by its owner thread (the
  /// integration's passes, GrainContacts' split); noteSplitStep files it and zeroes it.
  std::vector<double> split_busy_s;

  /// At the end of a step whose passes all ran on the split (every block timed in split_busy_s): keep
  /// each block's time among its last kSplitSamples, which the next splitBlocks weighs the blocks by.
  /// Else (a step partly on other blocks: a re-listing, a capture) only zero split_busy_s. Returns true
  /// when the blocks' times over the last kSplitSamples steps differ by more than kRebalance: then the
  /// caller re-cuts the blocks now (rebalance), not at the next re-listing, which may be hundreds of
  /// steps away (5 re-listings in 4,000 steps of the 4,042-sphere bench).
  bool noteSplitStep(bool timed);
  /// Cut the blocks again from the measured times, the list unchanged (spheres on the split only; between
  /// steps). `x`, `wall_grains` as for adopt.
  void rebalance(const std::vector<Vec3>& x, const std::vector<int>* wall_grains) {
    if (split > 1) splitBlocks(x, wall_grains);
  }
  // A cut costs ~100 us on the master (~570,000 instructions, callgrind; the 4,042-sphere bench, perf: 0.5 %
  // of a loaded 2-thread run's samples, which re-cut at almost every window of 128 steps under a load average
  // of 9), so a window of 256 steps and a 10 % threshold: at most ~0.4 us a step, and none once the blocks
  // stay balanced.
  static constexpr int kSplitSamples = 256;
  static constexpr double kRebalance = 1.10;

  std::vector<GrainPair> pairs;  ///< empty for a pairs-only list (patch_pairs instead)
  /// Polyhedra under the patch law (a pairs-only list; `pairs` empty): the pairs, in list order.
  std::vector<PatchPair> patch_pairs;
  /// Listed grain pairs, of either kind.
  long pairCount() const { return static_cast<long>(pairs.empty() ? patch_pairs.size() : pairs.size()); }
  /// The grains (a, b) of pair k, of either kind.
  std::array<int, 2> pairGrains(long k) const {
    if (!pairs.empty()) return {pairs[k].a, pairs[k].b};
    return {patch_pairs[k].a, patch_pairs[k].b};
  }
  std::vector<FeaturePair> features;
  // Hot copies for the contact loop, which scans every listed feature pair each step: the full records
  // (48 bytes) of a few 10^5 pairs stream megabytes per step; the contact loop reads only these
  // arrays (4 + 1 + 8 + 1 bytes a pair) and touches the record only for touching pairs. Safe because
  // feat_d0 is rounded down (a skip is never wrong) and the others are exact copies made at adopt().
  std::vector<float> feat_d0;                ///< d0 rounded down to float [m]
  std::vector<std::uint8_t> feat_touch;      ///< bit 0: touched at the last evaluation (xi may be non-zero)
  std::vector<std::array<int, 2>> feat_ref;  ///< (fa, fb) of each feature pair
  std::vector<std::uint8_t> feat_type;       ///< FeaturePairType of each feature pair
  // Feature blocks: each pair's range cut into runs of kFeatureBlock (the last one shorter), pair k's
  // blocks from pairs[k].block_begin. The contact loop tests a block before its features: a block whose
  // block_d0 (the float minimum of its feat_d0) is at least the pair's slack holds no feature the loop
  // would evaluate, and when its block_touch (the OR of its feat_touch) is 0 none whose history it would
  // reset, so skipping it whole takes the same decisions as the per-feature test, and the same bits.
  // block_touch stays that OR because only adopt() and the contact loop write feat_touch, and both
  // rewrite the block's byte with it. Packed example column: 3,520 pairs of ~99 feature pairs each, of
  // which ~8 are evaluated per step; blocks of 8 take Solver::step from 31,937 to 26,867 Ir per
  // particle-step (callgrind). Rejected: blocks of 4 (27,440) and of 16 (27,451); a cull of the list
  // build, which lists only pairs within the reach by exact distance already (docs/patch-contacts.md 5a).
  static constexpr int kFeatureBlock = 8;
  std::vector<float> block_d0;            ///< min of feat_d0 over each block [m]
  std::vector<std::uint8_t> block_touch;  ///< OR of feat_touch over each block

  // Clear bounds (feature_sum, polyhedra; docs/patch-contacts.md 5b): the d0 skip measures the motion since
  // the listing, which grows over the list's life (the packed example column evaluated 29,378 feature pairs
  // a step over its first 300 steps and 89,403 over 2,000, without a rebuild); these measure it since each
  // pair's last exact evaluation. pair_path[k] is a monotone bound of the relative motion of pair k's two
  // cores since adopt(): every contact loop adds |dx_a - dx_b| + rot_a + rot_b of the step (translation
  // since the last loop exactly, rotation by the chord 2 reach |q - q_prev|, rounded up;
  // GrainContacts::evaluate), so no core point of either grain has moved by more, relative to the other,
  // than pair_path(now) - pair_path(then) between two loops. A feature evaluated apart with a lower bound
  // `lb` of its core distance gets feat_clear = lb - r_a - r_b + pair_path - margin (rounded down to float):
  // while pair_path stays below it the distance is above r_a + r_b by more than round-off, so the
  // evaluation would find the pair apart again, and it is skipped (its flag and history are already zero:
  // a touching evaluation sets feat_clear to -inf). block_clear and pair_clear hold the minimum over the
  // block's features and the pair's blocks (a member skipped by d0 enters with its d0 bound moved into
  // the path frame, d0 - slack + pair_path). Reset by adopt() (-inf: no skip until evaluated) and by
  // forgetClear(). The same pairs are evaluated apart or skipped, touching pairs are evaluated as before:
  // the same touch lists and bits.
  std::vector<double> pair_path;   ///< (npair) relative motion bound since adopt() [m]
  std::vector<float> pair_clear;   ///< (npair) min of block_clear over the pair [m, path frame]
  std::vector<float> block_clear;  ///< min of feat_clear over each block [m, path frame]
  std::vector<float> feat_clear;   ///< pair_path below which the feature pair is apart [m]
  /// Every clear bound to -inf (nothing skipped by them until evaluated again); pair_path kept.
  void forgetClear() {
    constexpr float kNone = -std::numeric_limits<float>::infinity();
    std::fill(pair_clear.begin(), pair_clear.end(), kNone);
    std::fill(block_clear.begin(), block_clear.end(), kNone);
    std::fill(feat_clear.begin(), feat_clear.end(), kNone);
  }

  std::vector<PairForce> force;      ///< (npair) the last evaluation's forces
  std::vector<std::uint8_t> active;  ///< (npair) 1: the pair touched and its slot holds its force
  std::vector<PairEnergy> energy;    ///< (npair) track_energy only
  /// Grain -> its pairs in list order: entries incidence[incidence_begin[i] .. incidence_begin[i+1]),
  /// each 2 * pair + (1 if the grain is b). List order is what makes the gather's sum order fixed.
  std::vector<int> incidence_begin, incidence;

  /// Its heap by part (store.*), for Solver::memoryUse.
  void memory(std::vector<MemoryItem>& out) const {
    addItem(out, "store.pairs", HeapBytes{}.add(pairs, patch_pairs, active));
    addItem(out, "store.features", HeapBytes{}.add(features, feat_d0, feat_touch, feat_ref, feat_type));
    addItem(out, "store.feature_blocks", HeapBytes{}.add(block_d0, block_touch));
    addItem(out, "store.slots", HeapBytes{}.add(force, energy, incidence_begin, incidence));
    addItem(
        out, "store.split",
        HeapBytes{}.add(split_grain, split_pair, cross, cross_out, cross_in_begin, cross_in, cross_force));
    addItem(out, "store.old_lists", HeapBytes{}.add(old_pairs_, old_patch_pairs_, old_features_, old_touch_));
  }

 private:
  /// adopt() for a pairs-only list: patch_pairs from it, the histories merged by (a, b).
  void adoptPatchPairs(const World& w, const VerletList& list, int threads);
  /// incidence_begin, incidence of the pairs `ps` (GrainPair or PatchPair) over n grains, in list order.
  template <class Pair>
  void buildIncidence(const std::vector<Pair>& ps, int n);
  void splitBlocks(const std::vector<Vec3>& x, const std::vector<int>* wall_grains);
  /// Each block's step time over the samples filled: their lower octile (the 32nd of 256), not the
  /// mean or the median: a step in which the owner thread was descheduled (the machine shared) only adds
  /// time, and at load 5 on two cores the median of one block rose from 51 to 100 us between two windows
  /// of the same pile while the low octile stayed near the unloaded time.
  std::vector<double> blockTimes() const;

  std::vector<GrainPair> old_pairs_;
  std::vector<PatchPair> old_patch_pairs_;
  std::vector<FeaturePair> old_features_;
  std::vector<std::uint8_t> old_touch_;
  // The measured balance (splitBlocks): each block's last kSplitSamples step times, ring-buffered
  // (samples_[u * kSplitSamples + j]; sample_count_ of them filled), and the seconds per unit of guessed
  // weight measured on the grain ranges rate_grain_ (the blocks they were timed on; empty: none yet).
  std::vector<float> samples_;
  int sample_count_ = 0;
  int sample_next_ = 0;
  std::vector<int> rate_grain_;
  std::vector<double> rate_;
};

template <class DampingFn>
void ContactStore::adopt(const World& w, const VerletList& list, DampingFn g_n_of, int threads,
                         const std::vector<int>* wall_grains) {
  if (list.pairsOnly() && w.shape == GrainShape::kSpheroPolyhedron) {
    adoptPatchPairs(w, list, threads);
    return;
  }
  release(patch_pairs);
  old_pairs_.swap(pairs);
  old_features_.swap(features);
  old_touch_.swap(feat_touch);
  const std::vector<ListedPair>& lp = list.pairs();
  const std::vector<ListedFeature>& lf = list.features();
  pairs.resize(lp.size());
  const bool sphere = w.shape == GrainShape::kSphere;
  for (std::size_t k = 0; k < lp.size(); ++k) {
    const ListedPair& p = lp[k];
    const double m_eff = w.mass[p.a] * w.mass[p.b] / (w.mass[p.a] + w.mass[p.b]);
    const double d0 = sphere ? w.radius[p.a] + w.radius[p.b] : p.d0_min;  // GrainPair::rSum
    pairs[k] = {p.a, p.b, p.begin, p.end, Vec3::Zero(), Vec3::Zero(), false, 0, d0, m_eff, g_n_of(m_eff)};
  }
  features.resize(lf.size());
  for (std::size_t f = 0; f < lf.size(); ++f)
    features[f] = {lf[f].key, lf[f].fa, lf[f].fb, Vec3::Zero(), lf[f].d0};
  feat_touch.assign(features.size(), 0);
  // Move histories from the old lists: both are sorted by (a, b) and, within a pair, by key.
  std::size_t op = 0;
  for (GrainPair& p : pairs) {
    while (op < old_pairs_.size() &&
           (old_pairs_[op].a < p.a || (old_pairs_[op].a == p.a && old_pairs_[op].b < p.b)))
      ++op;
    if (op >= old_pairs_.size() || old_pairs_[op].a != p.a || old_pairs_[op].b != p.b) continue;
    const GrainPair& o = old_pairs_[op];
    p.xi = o.xi;
    p.roll = o.roll;
    p.touching = o.touching;
    int of = o.begin;
    for (int f = p.begin; f < p.end && of < o.end; ++f) {
      while (of < o.end && old_features_[of].key < features[f].key) ++of;
      if (of < o.end && old_features_[of].key == features[f].key) {
        features[f].xi = old_features_[of].xi;
        feat_touch[f] = old_touch_[of];
      }
    }
  }
  // The old lists are only the merge's input: free them (one allocation per rebuild) rather than hold a
  // second copy of every pair and feature pair for the whole run.
  release(old_pairs_);
  release(old_features_);
  release(old_touch_);
  feat_d0.resize(features.size());
  feat_ref.resize(features.size());
  feat_type.resize(features.size());
  for (std::size_t f = 0; f < features.size(); ++f) {
    feat_ref[f] = {features[f].fa, features[f].fb};
    feat_type[f] = featureKeyType(features[f].key);
    float d = static_cast<float>(features[f].d0);
    if (static_cast<double>(d) > features[f].d0) d = std::nextafter(d, 0.0f);  // conservative: round down
    feat_d0[f] = d;
  }
  block_d0.clear();
  block_touch.clear();
  for (GrainPair& p : pairs) {
    p.block_begin = static_cast<int>(block_d0.size());
    for (int f0 = p.begin; f0 < p.end; f0 += kFeatureBlock) {
      const int f1 = std::min(f0 + kFeatureBlock, p.end);
      float lo = feat_d0[f0];
      std::uint8_t any = 0;
      for (int f = f0; f < f1; ++f) {
        lo = std::min(lo, feat_d0[f]);
        any |= feat_touch[f];
      }
      block_d0.push_back(lo);
      block_touch.push_back(any);
    }
  }
  if (sphere) {
    release(pair_path);
    release(pair_clear);
    release(block_clear);
    release(feat_clear);
  } else {
    pair_path.assign(pairs.size(), 0.0);
    pair_clear.resize(pairs.size());
    block_clear.resize(block_d0.size());
    feat_clear.resize(features.size());
    forgetClear();
  }
  active.assign(pairs.size(), 0);
  slots = threads > 1 && !sphere;
  split = sphere ? std::max(threads, 1) : 1;
  if (split > 1) splitBlocks(w.x, wall_grains);
  if (!slots) {  // one thread, or spheres: 96 + 8 bytes a pair not held (docs/engine.md section 17)
    release(force);
    release(incidence_begin);
    release(incidence);
    return;
  }
  force.resize(pairs.size());
  buildIncidence(pairs, w.size());
}

template <class Pair>
void ContactStore::buildIncidence(const std::vector<Pair>& ps, int n) {
  // Incidence in list order.
  incidence_begin.assign(n + 1, 0);
  for (const Pair& p : ps) {
    ++incidence_begin[p.a + 1];
    ++incidence_begin[p.b + 1];
  }
  for (int i = 0; i < n; ++i) incidence_begin[i + 1] += incidence_begin[i];
  incidence.resize(2 * ps.size());
  std::vector<int> fill(incidence_begin.begin(), incidence_begin.end() - 1);
  for (std::size_t k = 0; k < ps.size(); ++k) {
    incidence[fill[ps[k].a]++] = 2 * static_cast<int>(k);
    incidence[fill[ps[k].b]++] = 2 * static_cast<int>(k) + 1;
  }
}

inline void ContactStore::adoptPatchPairs(const World& w, const VerletList& list, int threads) {
  // What adopt() does for a polyhedral list without feature pairs, on PatchPairs: the new pairs with zero
  // histories, the histories of the pairs that stay listed moved over by the sorted merge on (a, b), no
  // feature pairs, blocks or clear bounds, slots and incidence for more than one thread.
  release(pairs);
  old_patch_pairs_.swap(patch_pairs);
  const std::vector<ListedPair>& lp = list.pairs();
  patch_pairs.resize(lp.size());
  for (std::size_t k = 0; k < lp.size(); ++k)
    patch_pairs[k] = {lp[k].a, lp[k].b, Vec3::Zero(), 0.0, 0.0, false};
  std::size_t op = 0;
  for (PatchPair& p : patch_pairs) {
    const std::vector<PatchPair>& old = old_patch_pairs_;
    while (op < old.size() && (old[op].a < p.a || (old[op].a == p.a && old[op].b < p.b))) ++op;
    if (op >= old.size() || old[op].a != p.a || old[op].b != p.b) continue;
    p.xi = old[op].xi;
    p.twist = old[op].twist;
    p.k_twist = old[op].k_twist;
    p.touching = old[op].touching;
  }
  release(old_patch_pairs_);
  for (auto* v : {&features, &old_features_}) release(*v);
  for (auto* v : {&feat_touch, &old_touch_, &feat_type, &block_touch}) release(*v);
  release(feat_d0);
  release(feat_ref);
  release(block_d0);
  release(pair_path);
  release(pair_clear);
  release(block_clear);
  release(feat_clear);
  active.assign(patch_pairs.size(), 0);
  slots = threads > 1;
  split = 1;
  if (!slots) {
    release(force);
    release(incidence_begin);
    release(incidence);
    return;
  }
  force.resize(patch_pairs.size());
  buildIncidence(patch_pairs, w.size());
}

inline std::vector<double> ContactStore::blockTimes() const {
  const int S = split;
  std::vector<double> out(S, 0.0);
  std::vector<float> s(sample_count_);
  const int q = sample_count_ / 8;
  for (int u = 0; u < S && sample_count_ > 0; ++u) {
    std::copy_n(samples_.begin() + static_cast<long>(u) * kSplitSamples, sample_count_, s.begin());
    std::nth_element(s.begin(), s.begin() + q, s.end());
    out[u] = s[q];
  }
  return out;
}

inline bool ContactStore::noteSplitStep(bool timed) {
  const int S = split;
  if (S <= 1 || static_cast<int>(split_busy_s.size()) != S) return false;
  bool unbalanced = false;
  if (timed) {
    samples_.resize(static_cast<std::size_t>(S) * kSplitSamples);
    for (int u = 0; u < S; ++u)
      samples_[static_cast<std::size_t>(u) * kSplitSamples + sample_next_] =
          static_cast<float>(split_busy_s[u]);
    sample_next_ = (sample_next_ + 1) % kSplitSamples;
    sample_count_ = std::min(sample_count_ + 1, kSplitSamples);
    if (sample_next_ == 0 &&
        sample_count_ == kSplitSamples) {  // a full window: every kSplitSamples timed steps
      const std::vector<double> t = blockTimes();
      const double lo = *std::min_element(t.begin(), t.end());
      unbalanced = *std::max_element(t.begin(), t.end()) > kRebalance * lo;
    }
  }
  std::fill(split_busy_s.begin(), split_busy_s.end(), 0.0);
  return unbalanced;
}

inline void ContactStore::splitBlocks(const std::vector<Vec3>& x, const std::vector<int>* wall_grains) {
  const int n = static_cast<int>(x.size());
  const int S = split;
  const long np = static_cast<long>(pairs.size());
  // Block u starts at the first pair of the grain a where the pairs' cost passes u / S of the total. The
  // guessed cost, in instructions: a pair costing 14 if its spheres overlap now and 1 if not: about 550 and
  // 37 instructions a step (callgrind, runout_bench --model sphere --grains 5000: 2.42e6 touching pairs at
  // 514 in sphereTouching, 6.8e7 apart ones), and the overlapping ones crowd the pile's bottom, the low
  // indices. Equal pair counts gave the first of two threads twice the second's work; weights of 4 still
  // 1.7 times (2,398 against 1,432 million instructions). A wall candidate adds 12 at its grain: ~430
  // instructions a step (the walls of the 179 floor candidates, all in the first block, were 0.30e9 in the
  // same run, while the second thread had none). Each grain adds kGrainWeight for its two half steps, which
  // run on the same blocks (GrainBlocks).
  constexpr int kWallWeight = 12;
  constexpr int kGrainWeight = 2;
  // Then the measured correction. Equal instructions are not equal time: with the weights above the two
  // threads of the 4,042-sphere bench did 3.055e9 and 3.088e9 instructions, yet the first block took ~1.45x
  // the second's time (perf, the pile's bottom: touching pairs, whose divisions and square roots and
  // branches cost more time per instruction than the apart pairs' gap test). So each block's owner times
  // its work (split_busy_s, steady_clock: the passes of the first half, the pairs, the walls and the second
  // half), and here each block's step time over its last kSplitSamples steps (blockTimes), divided by its
  // guessed cost on the list being adopted, gives the seconds per unit of weight on its grains; the grains'
  // weights are scaled by the rate of the block they were timed in, and the new blocks cut the scaled total
  // in equal parts. A fixed point is a split whose blocks take equal time (the rates are then each block's
  // own). A low octile, so a step in which a thread was descheduled does not move the boundary; rates kept
  // across re-listings, so a re-listing after fewer than kMinSamples timed steps reuses the last ones.
  // The boundaries decide only which thread adds what, never the order of any grain's additions: a
  // measured, load-dependent split changes no bits (docs/engine.md section 15).
  constexpr int kMinSamples = 8;
  const std::size_t n_wall = wall_grains ? wall_grains->size() : 0;
  std::vector<std::uint8_t> weight(np);
  for (long k = 0; k < np; ++k) {
    const GrainPair& p = pairs[k];
    weight[k] = (x[p.b] - x[p.a]).squaredNorm() < p.rSum() * p.rSum() ? 14 : 1;
  }
  // The guessed cost of each grain: its pairs as a, its walls, its integration.
  std::vector<double> grain_cost(n, kGrainWeight);
  for (long k = 0; k < np; ++k) grain_cost[pairs[k].a] += weight[k];
  for (std::size_t h = 0; h < n_wall; ++h) grain_cost[(*wall_grains)[h]] += kWallWeight;
  const bool timed = sample_count_ >= kMinSamples && static_cast<int>(split_grain.size()) == S + 1 &&
                     split_grain[S] == n && static_cast<int>(samples_.size()) == S * kSplitSamples;
  if (timed) {
    const std::vector<double> t = blockTimes();
    std::vector<double> rate(S, 0.0);
    bool ok = true;
    for (int u = 0; u < S && ok; ++u) {
      double c = 0.0;
      for (int i = split_grain[u]; i < split_grain[u + 1]; ++i) c += grain_cost[i];
      rate[u] = t[u] / c;
      ok = c > 0.0 && rate[u] > 0.0 && std::isfinite(rate[u]);
    }
    if (ok) {
      // A block at more than 4 times another's rate is a measurement gone wrong (a thread descheduled for
      // most of the steps): clamped, so the split moves at most that far.
      const double lo = *std::max_element(rate.begin(), rate.end()) / 4.0;
      for (double& r : rate) r = std::max(r, lo);
      rate_grain_ = split_grain;
      rate_ = rate;
    }
  }
  sample_count_ = 0;
  sample_next_ = 0;
  if (static_cast<int>(rate_grain_.size()) == S + 1 && rate_grain_[S] == n) {
    const double r0 = rate_[0];
    for (int u = 0; u < S; ++u)
      for (int i = rate_grain_[u]; i < rate_grain_[u + 1]; ++i) grain_cost[i] *= rate_[u] / r0;
  }
  double total = 0.0;
  for (int i = 0; i < n; ++i) total += grain_cost[i];
  // The grain where the scaled cost passes u / S of the total starts block u. With freshly measured rates,
  // the boundary moves half way there from where it was: the rates are each block's average, so a step
  // part of the way converges to the equal-time split without overshooting on a cost that varies along
  // the block, and the noise of one window moves it half as far.
  std::vector<int> cut(S + 1, n);
  cut[0] = 0;
  double cost = 0.0;
  int u = 1;
  for (int i = 0; i < n && u < S; ++i) {
    while (u < S && cost * S >= total * u) cut[u++] = i;
    cost += grain_cost[i];
  }
  if (timed)
    for (int v = 1; v < S; ++v) cut[v] = (cut[v] + split_grain[v]) / 2;  // both increasing: so is cut
  split_grain = cut;
  split_pair.assign(S + 1, static_cast<int>(np));
  split_pair[0] = 0;
  split_busy_s.assign(S, 0.0);
  // Block u's pairs: those whose a lies in it, a range of the list (sorted by a).
  long k = 0;
  for (int v = 1; v < S; ++v) {
    while (k < np && pairs[k].a < split_grain[v]) ++k;
    split_pair[v] = static_cast<int>(k);
  }
  // The block of each pair's b, walking the blocks in order (a < b, so b's block is a's or later).
  cross.clear();
  cross_out.assign(S + 1, 0);
  cross_in_begin.assign(S + 1, 0);
  std::vector<int> b_block;  // of each cross pair, in list order
  for (int u = 0; u < S; ++u) {
    cross_out[u] = static_cast<int>(cross.size());
    for (int k = split_pair[u]; k < split_pair[u + 1]; ++k) {
      const int b = pairs[k].b;
      if (b < split_grain[u + 1]) continue;
      int v = u + 1;
      while (b >= split_grain[v + 1]) ++v;
      cross.push_back(k);
      b_block.push_back(v);
      ++cross_in_begin[v + 1];
    }
  }
  cross_out[S] = static_cast<int>(cross.size());
  for (int v = 0; v < S; ++v) cross_in_begin[v + 1] += cross_in_begin[v];
  cross_in.resize(cross.size());
  std::vector<int> fill(cross_in_begin.begin(), cross_in_begin.end() - 1);
  for (std::size_t j = 0; j < cross.size(); ++j) cross_in[fill[b_block[j]]++] = static_cast<int>(j);
  cross_force.resize(cross.size());
}

}  // namespace runout::engine
