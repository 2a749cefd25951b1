// The rough floor (docs/engine.md 7.1): a fixed layer of equal spheres on a triangular (hexagonal
// close-packed) lattice in the plane z = -r, so that their tops are at z = 0, the height of the flat floor.
// The layer is geometry, not grains: it is never integrated and never enters the broad phase; a grain at
// (x, y) can only touch the few lattice spheres of the lattice cells under it, which RoughFloorLattice
// finds by arithmetic on the lattice indices (forEachNear). The site positions are computed once here and
// only read afterwards (by the contact loop, the output and the tests).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "engine/base/math.h"

namespace runout::engine {

/// What a rough floor is: the sphere radius and how far the layer extends. A radius of 0: no rough floor.
struct RoughFloorDef {
  double sphere_radius_m = 0.0;  ///< radius r_f of every fixed sphere; lattice spacing 2 r_f (touching) [m]
  double extent_m = 0.0;  ///< the layer holds the sites whose centre lies within this of the z axis [m]
};

/// The most fixed spheres a rough floor may hold (24 MB of positions); buildColumn refuses a larger one.
inline constexpr std::int64_t kMaxRoughFloorSites = 1000000;

/// The lattice: site (i, j) of row j is at ((i + (j mod 2) / 2) a, j a sqrt(3)/2, -r_f), a = 2 r_f, for the
/// sites within RoughFloorDef::extent_m of the axis. Sites are numbered row by row (j, then i, ascending).
class RoughFloorLattice {
 public:
  RoughFloorLattice() = default;
  explicit RoughFloorLattice(const RoughFloorDef& def);

  /// How many sites a def gives, without building them (for the size bound).
  static std::int64_t siteCount(const RoughFloorDef& def);

  bool empty() const { return sites_.empty(); }
  const RoughFloorDef& def() const { return def_; }
  double sphereRadius() const { return def_.sphere_radius_m; }
  double spacing() const { return a_; }
  /// Centres of the fixed spheres [m], in site order.
  const std::vector<Vec3>& sites() const { return sites_; }
  /// Index of site (i, j), or -1 outside the layer.
  int site(int i, int j) const {
    if (j < -rows_half_ || j > rows_half_) return -1;
    const int k = j + rows_half_;
    if (i < i_lo_[k] || i > i_hi_[k]) return -1;
    return row_begin_[k] + (i - i_lo_[k]);
  }
  /// Whether a grain reaching r from its centre p (a sphere's radius, a polyhedron's bounding radius) could
  /// only touch sites that exist: its centre plus the contact reach r + r_f is within extent_m of the axis.
  /// A grain past it is at the layer's edge (FailureKind::kLeftFloor).
  bool covers(const Vec3& p, double r) const {
    return std::hypot(p.x(), p.y()) + r + def_.sphere_radius_m <= def_.extent_m;
  }

  /// Call f(site index) for every site whose centre lies within `reach` of p in x and in y (a box, so a
  /// superset of the spheres within reach; at most 3 x 3 for reach <= a), in site order; nothing when p is
  /// farther than `reach` above the plane of the centres. The caller measures the exact distance.
  template <class F>
  void forEachNear(const Vec3& p, double reach, F&& f) const {
    if (sites_.empty() || p.z() + def_.sphere_radius_m >= reach) return;
    const int j0 = static_cast<int>(std::ceil((p.y() - reach) / h_));
    const int j1 = static_cast<int>(std::floor((p.y() + reach) / h_));
    for (int j = j0; j <= j1; ++j) {
      const double off = (j & 1) ? 0.5 : 0.0;  // two's complement: -1 & 1 == 1, rows alternate for j < 0
      const int i0 = static_cast<int>(std::ceil((p.x() - reach) / a_ - off));
      const int i1 = static_cast<int>(std::floor((p.x() + reach) / a_ - off));
      for (int i = i0; i <= i1; ++i) {
        const int s = site(i, j);
        if (s >= 0) f(s);
      }
    }
  }

  /// Adds the heap its rows and sites hold to `bytes` and their heap blocks to `blocks`.
  void heap(std::size_t& bytes, std::size_t& blocks) const {
    for (const std::vector<int>* v : {&i_lo_, &i_hi_, &row_begin_}) {
      bytes += v->capacity() * sizeof(int);
      blocks += v->capacity() > 0 ? 1 : 0;
    }
    bytes += sites_.capacity() * sizeof(Vec3);
    blocks += sites_.capacity() > 0 ? 1 : 0;
  }

 private:
  RoughFloorDef def_;
  double a_ = 0.0;  ///< spacing 2 r_f [m]
  double h_ = 0.0;  ///< row spacing a sqrt(3) / 2 [m]
  int rows_half_ = -1;
  std::vector<int> i_lo_, i_hi_, row_begin_;  ///< per row j + rows_half_
  std::vector<Vec3> sites_;
};

}  // namespace runout::engine
