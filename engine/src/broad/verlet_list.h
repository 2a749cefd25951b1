// Broad phase, second half: the Verlet lists. Grain pairs from the cell grid; for polyhedra the feature
// pairs within r_A + r_B + skin (a slab test along the line of centres, then a cull by the other core
// dilated by the reach, then the exact feature distance). Each grain has its own reference configuration
// (x_ref, q_ref: where it was when it was last listed), and the lists hold every pair that is within the
// skin *at the reference configurations* (or a superset). A grain whose core may have moved half the skin
// from its reference (needsRebuild) is re-listed alone: its reference becomes its present configuration
// and only its pairs are recomputed (rebuildMoved); the other grains keep theirs. Between re-listings the
// motion bounds dx, rot (from each grain's own reference) let the contact loop skip listed pairs that
// cannot touch. docs/engine.md section 3 has the argument.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "broad/cell_grid.h"
#include "engine/world/world.h"

namespace runout::engine {

/// A listed grain pair; its features are [begin, end) of VerletList::features (polyhedra).
struct ListedPair {
  int a, b;  ///< a < b
  int begin, end;
  double d0_min;  ///< smallest feature d0 of the pair (polyhedra) [m]
};

/// A listed feature pair.
struct ListedFeature {
  std::uint64_t key;  ///< narrow/feature_key.h; sorted within a grain pair
  int fa, fb;         ///< global feature indices (edge / vertex / face by type)
  double d0;          ///< lower bound of the core feature distance at the reference configurations [m]
};

class VerletList {
 public:
  /// Size the per-grain arrays for `w` (reach: the farthest core vertex from the centre).
  void init(const World& w);

  /// Whether the core of some grain may have moved more than half the skin from its reference. For
  /// polyhedra it refreshes dx and rot, which the contact loop reads.
  bool needsRebuild(const World& w, double skin_m, int threads);

  /// New lists for the current configuration, every grain re-listed (pairs and features, sorted by
  /// (a, b) then key).
  void rebuild(const World& w, double skin_m, int threads);

  /// Polyhedra: list grain pairs only, no feature pairs (the `patch` law builds its manifold from the two
  /// cores and reads only the pair's d0_min, here a lower bound on the core distance from the face planes).
  /// `reach_factor`: the pair is kept while its cores may come within reach_factor (r_a + r_b) + skin.
  void setPairsOnly(bool on, double reach_factor = 1.0) {
    pairs_only_ = on;
    pairs_reach_factor_ = reach_factor;
  }
  /// Whether setPairsOnly is on (the lists are the patch law's).
  bool pairsOnly() const { return pairs_only_; }

  /// After needsRebuild() said yes: re-list the grains that moved past half the skin, together with those
  /// past a quarter of it for spheres, a sixteenth for polyhedra (they would cross soon, each crossing
  /// costing a pass over the lists; a kept polyhedron's motion widens its pairs' d0 skip), and only
  /// their pairs; every grain when that set is more than a quarter of them (a full rebuild is then
  /// cheaper). Pairs and features stay sorted. Returns the number of grains re-listed.
  int rebuildMoved(const World& w, double skin_m, int threads);

  const std::vector<ListedPair>& pairs() const { return pairs_; }
  const std::vector<ListedFeature>& features() const { return features_; }
  /// Polyhedra, one per pair: dx_a - dx_b when the pair was listed (zero for pairs of a full rebuild).
  /// Features d0 apart when listed are at least d0 - |dx_a - dx_b - dx0| - rot_a - rot_b apart now: the
  /// relative translation since the listing is exact, so a pair re-listed beside a grain that keeps an old
  /// reference does not count that grain's earlier motion (docs/engine.md 3).
  const std::vector<Vec3>& pairDx0() const { return pair_dx0_; }
  /// Motion since each grain's reference, for polyhedra (see pairDx0 for the skip test they enter).
  const std::vector<Vec3>& dx() const { return dx_; }          ///< (ngrain) x - x_ref [m]
  const std::vector<double>& rot() const { return rot_; }      ///< (ngrain) rotational displacement bound [m]
  const std::vector<double>& reach() const { return reach_; }  ///< (ngrain) [m]
  /// (ngrain) each grain's reference position, where it was last listed [m]. Until its next re-listing
  /// a sphere stays within half the skin of it (needsRebuild), which the wall candidates rely on.
  const std::vector<Vec3>& xRef() const { return x_ref_; }

  /// Its heap by part (list.*), for Solver::memoryUse.
  void memory(std::vector<MemoryItem>& out) const;

 private:
  struct Scratch {  // per thread, grown once
    std::vector<double> proj_a, proj_b;
    std::vector<char> keep_a, keep_b;
    std::vector<int> edges_a, edges_b;
    std::vector<ListedPair> pairs;
    std::vector<ListedFeature> features;
    std::vector<Vec3> pair_dx0;
  };
  /// Feature pairs of (a, b) listed from the present configuration. `margin` bounds how far the present
  /// cores of a and b lie from their reference ones (0 for grains being re-listed): a pair is listed
  /// when its present distance is below r_a + r_b + skin + margin. `rot_margin` is the rotational part of
  /// it, and d0 = distance - rot_margin: the translational part is carried exactly by the pair's dx0.
  void polyFeatures(const World& w, double skin, double margin, double rot_margin, int a, int b,
                    Scratch& s) const;
  /// Under setPairsOnly: the grain pair alone, kept by the face-plane bound, with the same margins.
  void polyPair(const World& w, double skin, double margin, double rot_margin, int a, int b,
                Scratch& s) const;
  /// Pairs and feature pairs of every candidate in cand_ (in parallel blocks joined in order) into
  /// `pairs`, `feats` (cleared first). `relisted`: null for a full rebuild, else the grains re-listed
  /// (the others get a margin of dx + rot).
  void candidateFeatures(const World& w, double skin, int threads, const std::vector<char>* relisted,
                         std::vector<ListedPair>& pairs, std::vector<ListedFeature>& feats,
                         std::vector<Vec3>& dx0);

  CellGrid grid_;
  std::vector<std::pair<int, int>> cand_;
  std::vector<ListedPair> pairs_, new_pairs_;
  std::vector<ListedFeature> features_, new_features_;
  std::vector<Vec3> pair_dx0_, new_pair_dx0_;  ///< polyhedra: pairDx0
  std::vector<ListedPair> scratch_pairs_;      ///< rebuildMoved: the re-listed grains' pairs
  std::vector<ListedFeature> scratch_features_;
  std::vector<Vec3> scratch_dx0_;
  std::vector<int> relist_;        ///< grains re-listed by rebuildMoved
  std::vector<char> relist_flag_;  ///< (ngrain) 1: in relist_
  std::vector<Vec3> x_ref_;
  std::vector<Quat> q_ref_;
  std::vector<double> reach_;
  std::vector<Vec3> dx_;
  std::vector<double> rot_;
  std::vector<double> face_c_;  ///< (nface) plane offsets n.x, during a rebuild only [m]
  /// (nface) world face normals, during a rebuild only, where the world keeps none (World::keep_normal_world)
  std::vector<Vec3> face_n_;
  const Vec3* nw_ = nullptr;  ///< during a rebuild: the world face normals, w.normal_world or face_n_
  std::vector<Scratch> scratch_;
  std::vector<char> flags_;  ///< needsRebuild: one flag per thread block
  bool pairs_only_ = false;  ///< setPairsOnly
  double pairs_reach_factor_ = 1.0;
};

}  // namespace runout::engine
