#include "engine/world/rough_floor.h"

#include <algorithm>

namespace runout::engine {
namespace {

/// Row j's column range [i_lo, i_hi] of the sites within `extent` of the axis (empty when i_lo > i_hi).
void rowRange(double a, double h, double extent, int j, int& i_lo, int& i_hi) {
  const double y = j * h;
  const double xm = std::sqrt(std::max(0.0, extent * extent - y * y));
  const double off = (j & 1) ? 0.5 : 0.0;
  i_lo = static_cast<int>(std::ceil(-xm / a - off));
  i_hi = static_cast<int>(std::floor(xm / a - off));
}

}  // namespace

std::int64_t RoughFloorLattice::siteCount(const RoughFloorDef& def) {
  if (!(def.sphere_radius_m > 0.0) || !(def.extent_m >= 0.0)) return 0;
  const double a = 2.0 * def.sphere_radius_m, h = a * std::sqrt(3.0) / 2.0;
  if (def.extent_m / h > 1e7) return kMaxRoughFloorSites + 1;  // far past the bound; do not loop
  const int rows_half = static_cast<int>(std::floor(def.extent_m / h));
  std::int64_t n = 0;
  for (int j = -rows_half; j <= rows_half; ++j) {
    int lo = 0, hi = 0;
    rowRange(a, h, def.extent_m, j, lo, hi);
    n += std::max(0, hi - lo + 1);
  }
  return n;
}

RoughFloorLattice::RoughFloorLattice(const RoughFloorDef& def) : def_(def) {
  if (!(def.sphere_radius_m > 0.0)) return;
  a_ = 2.0 * def.sphere_radius_m;
  h_ = a_ * std::sqrt(3.0) / 2.0;
  rows_half_ = static_cast<int>(std::floor(def.extent_m / h_));
  const int rows = 2 * rows_half_ + 1;
  i_lo_.resize(rows);
  i_hi_.resize(rows);
  row_begin_.resize(rows);
  int n = 0;
  for (int k = 0; k < rows; ++k) {
    const int j = k - rows_half_;
    rowRange(a_, h_, def.extent_m, j, i_lo_[k], i_hi_[k]);
    row_begin_[k] = n;
    n += std::max(0, i_hi_[k] - i_lo_[k] + 1);
  }
  sites_.reserve(n);
  for (int k = 0; k < rows; ++k) {
    const int j = k - rows_half_;
    const double off = (j & 1) ? 0.5 : 0.0;
    for (int i = i_lo_[k]; i <= i_hi_[k]; ++i)
      sites_.emplace_back((i + off) * a_, j * h_, -def.sphere_radius_m);
  }
}

}  // namespace runout::engine
