// Broad phase, first half: a cell grid over the grains' reference centres that lists every grain pair
// whose bounding balls, dilated by the skin, overlap there.
#pragma once

#include <utility>
#include <vector>

#include "engine/world/world.h"
#include "world/heap_bytes.h"

namespace runout::engine {

/// A uniform grid with cell edge >= 2 max(bound) + skin, so every such pair lies in neighbouring cells.
/// The positions are the Verlet list's reference centres (the centre of each grain at its last
/// re-listing), not the current ones: the list is a function of the reference configuration, which is
/// what lets one grain be re-listed alone (broad/verlet_list.h).
class CellGrid {
 public:
  /// Bin `x` (one reference centre per grain of `w`) for the next search; a search frees the bins.
  void build(const World& w, const std::vector<Vec3>& x, double skin_m);

  /// Every grain pair (i < j) with |x_i - x_j| < bound_i + bound_j + skin, sorted. `threads` for the search.
  void allPairs(const World& w, const std::vector<Vec3>& x, int threads,
                std::vector<std::pair<int, int>>& out);

  /// The pairs of the grains `who` (sorted; `in_who[i]` flags them) with any grain, as (min, max), each
  /// once (a pair of two listed grains too), sorted.
  void pairsOf(const World& w, const std::vector<Vec3>& x, const std::vector<int>& who,
               const std::vector<char>& in_who, int threads, std::vector<std::pair<int, int>>& out);

  /// The hook for pairs that never need a contact: every pair is kept today. Fixed grains (a rough
  /// floor) will return false here for a fixed-fixed pair, and both searches above go through it.
  /// Adds its bins and per-thread buffers to `h` (Solver::memoryUse).
  void heap(HeapBytes& h) const { h.add(cell_start_, cell_grain_, grain_cell_, fill_, per_thread_); }

  static bool wanted(const World& /*w*/, int /*i*/, int /*j*/) { return true; }

 private:
  /// Grains j in the 27 cells around i's cell with the pair test passed to `emit(j)`.
  template <class Emit>
  void around(const World& w, const std::vector<Vec3>& x, int i, Emit&& emit) const;
  void join(std::vector<std::pair<int, int>>& out);

  double skin_ = 0.0, cell_ = 1.0;
  Vec3 lo_ = Vec3::Zero();
  long dims_[3] = {1, 1, 1};
  std::vector<int> cell_start_, cell_grain_, grain_cell_, fill_;
  std::vector<std::vector<std::pair<int, int>>> per_thread_;
};

}  // namespace runout::engine
