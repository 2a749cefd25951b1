// Narrow phase of two spheres: whether they touch, and the normal and overlap if they do.
#pragma once

#include <cmath>

#include "engine/base/math.h"

namespace runout::engine {

/// Sphere A at xa (radius ra) against sphere B at xb (radius rb). Returns false when they do not touch;
/// else n (A -> B), overlap = ra + rb - |xb - xa| and the distance.
[[gnu::always_inline]] inline bool sphereGap(const Vec3& xa, const Vec3& xb, double r_sum, Vec3& n,
                                             double& overlap) {
  const Vec3 d = xb - xa;
  const double d2 = d.squaredNorm();
  if (d2 >= r_sum * r_sum) return false;
  const double dist = std::sqrt(d2);
  n = d / dist;
  overlap = r_sum - dist;
  return true;
}

}  // namespace runout::engine
