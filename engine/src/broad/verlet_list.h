// Broad phase, second half: the Verlet lists. Grain pairs from the cell grid; for polyhedra the feature
// pairs within r_A + r_B + skin (a slab test along the line of centres, then a cull by the other core
// dilated by the reach, then the exact feature distance). The lists stay valid until some core point
// moved half the skin (needsRebuild); between rebuilds the motion bounds dx, rot let the contact loop
// skip listed pairs that cannot touch.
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
  double d0_min;  ///< smallest feature distance at the rebuild (polyhedra) [m]
};

/// A listed feature pair.
struct ListedFeature {
  std::uint64_t key;  ///< narrow/feature_key.h; sorted within a grain pair
  int fa, fb;         ///< global feature indices (edge / vertex / face by type)
  double d0;          ///< core feature distance at the rebuild [m]
};

class VerletList {
 public:
  /// Size the per-grain arrays for `w` (reach: the farthest core vertex from the centre).
  void init(const World& w);

  /// Whether some core point may have moved more than half the skin since the last rebuild. For
  /// polyhedra it refreshes dx and rot, which the contact loop reads.
  bool needsRebuild(const World& w, double skin_m, int threads);

  /// New lists for the current configuration (pairs and features, sorted by (a, b) then key).
  void rebuild(const World& w, double skin_m, int threads);

  /// Polyhedra: list grain pairs only, no feature pairs (the `patch` law builds its manifold from the two
  /// cores and reads only the pair's d0_min, here a lower bound on the core distance from the face planes).
  /// `reach_factor`: the pair is kept while its cores may come within reach_factor (r_a + r_b) + skin.
  void setPairsOnly(bool on, double reach_factor = 1.0) {
    pairs_only_ = on;
    pairs_reach_factor_ = reach_factor;
  }

  const std::vector<ListedPair>& pairs() const { return pairs_; }
  const std::vector<ListedFeature>& features() const { return features_; }
  /// Motion since the last rebuild, for polyhedra: features d0 apart then are at least
  /// d0 - |dx_a - dx_b| - rot_a - rot_b apart now.
  const std::vector<Vec3>& dx() const { return dx_; }          ///< (ngrain) x - x_ref [m]
  const std::vector<double>& rot() const { return rot_; }      ///< (ngrain) rotational displacement bound [m]
  const std::vector<double>& reach() const { return reach_; }  ///< (ngrain) [m]

 private:
  struct Scratch {  // per thread, grown once
    std::vector<double> proj_a, proj_b;
    std::vector<char> keep_a, keep_b;
    std::vector<int> edges_a, edges_b;
    std::vector<ListedPair> pairs;
    std::vector<ListedFeature> features;
  };
  void polyFeatures(const World& w, double skin, int a, int b, Scratch& s) const;
  void polyPair(const World& w, double skin, int a, int b, Scratch& s) const;

  CellGrid grid_;
  std::vector<std::pair<int, int>> cand_;
  std::vector<ListedPair> pairs_;
  std::vector<ListedFeature> features_;
  std::vector<Vec3> x_ref_;
  std::vector<Quat> q_ref_;
  std::vector<double> reach_;
  std::vector<Vec3> dx_;
  std::vector<double> rot_;
  std::vector<double> face_c_;  ///< (nface) plane offsets n.x at the rebuild [m]
  std::vector<Scratch> scratch_;
  std::vector<char> flags_;  ///< needsRebuild: one flag per thread block
  bool pairs_only_ = false;  ///< setPairsOnly
  double pairs_reach_factor_ = 1.0;
};

}  // namespace runout::engine
