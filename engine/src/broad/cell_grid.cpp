#include "broad/cell_grid.h"

#include <algorithm>

#include "base/parallel.h"
#include "base/release.h"

namespace runout::engine {

void CellGrid::build(const World& w, const std::vector<Vec3>& x, double skin) {
  const int n = w.size();
  skin_ = skin;
  if (n == 0) return;
  double bmax = 0.0;
  Vec3 lo = x[0], hi = x[0];
  for (int i = 0; i < n; ++i) {
    bmax = std::max(bmax, w.bound_radius[i]);
    lo = lo.cwiseMin(x[i]);
    hi = hi.cwiseMax(x[i]);
  }
  double cell = 2.0 * bmax + skin;
  for (;;) {
    long total = 1;
    for (int k = 0; k < 3; ++k) {
      dims_[k] = static_cast<long>((hi[k] - lo[k]) / cell) + 1;
      total *= dims_[k];
    }
    if (total <= 4L * n + 64) break;  // a sparse spread: coarsen rather than allocate empty cells
    cell *= 1.5;
  }
  cell_ = cell;
  lo_ = lo;
  const long ncell = dims_[0] * dims_[1] * dims_[2];
  grain_cell_.resize(n);
  cell_start_.assign(ncell + 1, 0);
  auto cellOf = [&](const Vec3& p, int k) {
    return std::min<long>(dims_[k] - 1, static_cast<long>((p[k] - lo_[k]) / cell_));
  };
  for (int i = 0; i < n; ++i) {
    const long c = (cellOf(x[i], 2) * dims_[1] + cellOf(x[i], 1)) * dims_[0] + cellOf(x[i], 0);
    grain_cell_[i] = static_cast<int>(c);
    ++cell_start_[c + 1];
  }
  for (long c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_grain_.resize(n);
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (int i = 0; i < n; ++i) cell_grain_[fill_[grain_cell_[i]]++] = i;
}

template <class Emit>
void CellGrid::around(const World& w, const std::vector<Vec3>& x, int i, Emit&& emit) const {
  const long c = grain_cell_[i];
  const long cx = c % dims_[0], cy = (c / dims_[0]) % dims_[1], cz = c / (dims_[0] * dims_[1]);
  for (long dz = -1; dz <= 1; ++dz) {
    const long z = cz + dz;
    if (z < 0 || z >= dims_[2]) continue;
    for (long dy = -1; dy <= 1; ++dy) {
      const long y = cy + dy;
      if (y < 0 || y >= dims_[1]) continue;
      for (long dx = -1; dx <= 1; ++dx) {
        const long xx = cx + dx;
        if (xx < 0 || xx >= dims_[0]) continue;
        const long cc = (z * dims_[1] + y) * dims_[0] + xx;
        for (int s = cell_start_[cc]; s < cell_start_[cc + 1]; ++s) {
          const int j = cell_grain_[s];
          if (j == i) continue;
          const double reach = w.bound_radius[i] + w.bound_radius[j] + skin_;
          if ((x[j] - x[i]).squaredNorm() < reach * reach) emit(j);
        }
      }
    }
  }
}

void CellGrid::join(std::vector<std::pair<int, int>>& out) {
  std::size_t total = 0;
  for (const auto& c : per_thread_) total += c.size();
  out.reserve(total);
  for (auto& c : per_thread_) {
    out.insert(out.end(), c.begin(), c.end());
    release(c);
  }
  std::sort(out.begin(), out.end());
  // The bins are rebuilt at each rebuild: not held in between (up to 4 n + 64 cells, ~40 bytes a grain).
  release(cell_start_);
  release(cell_grain_);
  release(grain_cell_);
  release(fill_);
}

void CellGrid::allPairs(const World& w, const std::vector<Vec3>& x, int threads,
                        std::vector<std::pair<int, int>>& out) {
  out.clear();
  const int n = w.size();
  if (n == 0) return;
  // The search in parallel over grains, each thread into its own list; the lists are joined and sorted,
  // so the result does not depend on the split.
  const int nt = loopThreads(threads, n);
  per_thread_.resize(nt);
  for (auto& c : per_thread_) c.clear();
  parallelRun(nt, [&](int t, int T) {
    std::vector<std::pair<int, int>>& cand = per_thread_[t];
    const auto [lo_i, hi_i] = blockOf(n, t, T);
    for (int i = static_cast<int>(lo_i); i < hi_i; ++i)
      around(w, x, i, [&](int j) {
        if (j > i && wanted(w, i, j)) cand.emplace_back(i, j);
      });
  });
  join(out);
}

void CellGrid::pairsOf(const World& w, const std::vector<Vec3>& x, const std::vector<int>& who,
                       const std::vector<char>& in_who, int threads, std::vector<std::pair<int, int>>& out) {
  out.clear();
  const long m = static_cast<long>(who.size());
  const int nt = loopThreads(threads, m);
  per_thread_.resize(nt);
  for (auto& c : per_thread_) c.clear();
  parallelRun(nt, [&](int t, int T) {
    std::vector<std::pair<int, int>>& cand = per_thread_[t];
    const auto [lo, hi] = blockOf(m, t, T);
    for (long k = lo; k < hi; ++k) {
      const int i = who[k];
      around(w, x, i, [&](int j) {
        if (in_who[j] && j < i) return;  // that pair comes from j
        if (wanted(w, i, j)) cand.emplace_back(std::min(i, j), std::max(i, j));
      });
    }
  });
  join(out);
}

}  // namespace runout::engine
