#include "broad/cell_grid.h"

#include <algorithm>
#include <array>

#include "base/parallel.h"

namespace runout::engine {

void CellGrid::candidatePairs(const World& w, double skin, int threads,
                              std::vector<std::pair<int, int>>& out) {
  out.clear();
  const int n = w.size();
  if (n == 0) return;
  double bmax = 0.0;
  Vec3 lo = w.x[0], hi = w.x[0];
  for (int i = 0; i < n; ++i) {
    bmax = std::max(bmax, w.bound_radius[i]);
    lo = lo.cwiseMin(w.x[i]);
    hi = hi.cwiseMax(w.x[i]);
  }
  double cell = 2.0 * bmax + skin;
  std::array<long, 3> dims{};
  for (;;) {
    long total = 1;
    for (int k = 0; k < 3; ++k) {
      dims[k] = static_cast<long>((hi[k] - lo[k]) / cell) + 1;
      total *= dims[k];
    }
    if (total <= 4L * n + 64) break;  // a sparse spread: coarsen rather than allocate empty cells
    cell *= 1.5;
  }
  const long ncell = dims[0] * dims[1] * dims[2];
  grain_cell_.resize(n);
  cell_start_.assign(ncell + 1, 0);
  auto cellOf = [&](const Vec3& p, int k) {
    return std::min<long>(dims[k] - 1, static_cast<long>((p[k] - lo[k]) / cell));
  };
  for (int i = 0; i < n; ++i) {
    const long c = (cellOf(w.x[i], 2) * dims[1] + cellOf(w.x[i], 1)) * dims[0] + cellOf(w.x[i], 0);
    grain_cell_[i] = static_cast<int>(c);
    ++cell_start_[c + 1];
  }
  for (long c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_grain_.resize(n);
  {
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int i = 0; i < n; ++i) cell_grain_[fill[grain_cell_[i]]++] = i;
  }
  // The search in parallel over grains, each thread into its own list; the lists are joined and sorted,
  // so the result does not depend on the split.
  const int nt = loopThreads(threads, n);
  per_thread_.resize(nt);
  for (auto& c : per_thread_) c.clear();
  parallelRun(nt, [&](int t, int T) {
    std::vector<std::pair<int, int>>& cand = per_thread_[t];
    const auto [lo_i, hi_i] = blockOf(n, t, T);
    for (int i = static_cast<int>(lo_i); i < hi_i; ++i) {
      const long c = grain_cell_[i];
      const long cx = c % dims[0], cy = (c / dims[0]) % dims[1], cz = c / (dims[0] * dims[1]);
      for (long dz = -1; dz <= 1; ++dz) {
        const long z = cz + dz;
        if (z < 0 || z >= dims[2]) continue;
        for (long dy = -1; dy <= 1; ++dy) {
          const long y = cy + dy;
          if (y < 0 || y >= dims[1]) continue;
          for (long dx = -1; dx <= 1; ++dx) {
            const long x = cx + dx;
            if (x < 0 || x >= dims[0]) continue;
            const long cc = (z * dims[1] + y) * dims[0] + x;
            for (int s = cell_start_[cc]; s < cell_start_[cc + 1]; ++s) {
              const int j = cell_grain_[s];
              if (j <= i) continue;
              const double reach = w.bound_radius[i] + w.bound_radius[j] + skin;
              if ((w.x[j] - w.x[i]).squaredNorm() < reach * reach) cand.emplace_back(i, j);
            }
          }
        }
      }
    }
  });
  std::size_t total = 0;
  for (const auto& c : per_thread_) total += c.size();
  out.reserve(total);
  for (const auto& c : per_thread_) out.insert(out.end(), c.begin(), c.end());
  std::sort(out.begin(), out.end());
}

}  // namespace runout::engine
