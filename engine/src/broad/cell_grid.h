// Broad phase, first half: a cell grid over grain centres that lists every grain pair whose bounding
// balls, dilated by the skin, overlap.
#pragma once

#include <utility>
#include <vector>

#include "engine/world/world.h"

namespace runout::engine {

/// A uniform grid with cell edge >= 2 max(bound) + skin, so every such pair lies in neighbouring cells.
class CellGrid {
 public:
  /// Grain pairs (i < j) with |x_i - x_j| < bound_i + bound_j + skin, sorted. `threads` for the search.
  void candidatePairs(const World& w, double skin_m, int threads, std::vector<std::pair<int, int>>& out);

 private:
  std::vector<int> cell_start_, cell_grain_, grain_cell_;
  std::vector<std::vector<std::pair<int, int>>> per_thread_;
};

}  // namespace runout::engine
