// Closest points between the features of sphero-polyhedral cores: segment-segment and point-polygon.
// Both are continuous functions of the configuration (distances between closed sets), which is what
// makes the summed feature-pair potential of Galindo-Torres et al. (2010) conservative. Inline: these
// run in the innermost contact loop.
#pragma once

#include <algorithm>

#include "engine/base/math.h"

namespace runout::engine {

/// Two edges whose directions satisfy sin^2(angle) below this are treated as parallel (relative to the
/// edge lengths, so the test is scale free). 1e-10 is an angle of 1e-5 rad.
inline constexpr double kParallelSin2 = 1e-10;

/// Closest points ca on segment [p0,p1] and cb on [q0,q1]. Parallel (and near-parallel) segments
/// get the middle of their overlap, so aligned edges push through the centre of the shared part
/// instead of an arbitrary end. Zero-length segments are handled as points.
[[gnu::always_inline]] inline void closestSegmentSegment(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                                         const Vec3& q1, Vec3& ca, Vec3& cb) {
  const Vec3 u = p1 - p0;
  const Vec3 v = q1 - q0;
  const Vec3 r = p0 - q0;
  const double a = u.squaredNorm();
  const double e = v.squaredNorm();
  const double f = v.dot(r);
  constexpr double kTiny = 1e-300;
  double s = 0.0;
  double t = 0.0;
  if (a <= kTiny && e <= kTiny) {
    ca = p0;
    cb = q0;
    return;
  }
  if (a <= kTiny) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = u.dot(r);
    if (e <= kTiny) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = u.dot(v);
      const double denom = a * e - b * b;
      if (denom > kParallelSin2 * a * e) {
        s = std::clamp((b * f - c * e) / denom, 0.0, 1.0);
      } else {
        // Parallel: middle of the overlap of q's projection onto p's parameter range.
        const double sq0 = -c / a;       // (q0 - p0).u / a
        const double sq1 = sq0 + b / a;  // (q1 - p0).u / a
        const double lo = std::max(0.0, std::min(sq0, sq1));
        const double hi = std::min(1.0, std::max(sq0, sq1));
        if (lo <= hi) {
          s = 0.5 * (lo + hi);
        } else {
          s = std::max(sq0, sq1) < 0.0 ? 0.0 : 1.0;  // no overlap: the end of p facing q
        }
      }
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  ca = p0 + s * u;
  cb = q0 + t * v;
}

/// Closest point on segment [a,b] to p.
inline Vec3 closestPointSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 1e-300) return a;
  return a + std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) * ab;
}

/// Closest point to p on a closed convex planar polygon given by a ring of global vertex indices into
/// `verts` and its unit normal. Inside the polygon this is the projection; outside, the nearest point
/// on the edges whose inside test failed (for a convex polygon the nearest point lies on one of them).
[[gnu::always_inline]] inline Vec3 closestPointPolygon(const Vec3& p, const Vec3* verts, const int* ring,
                                                       int n, const Vec3& normal) {
  const Vec3 v0 = verts[ring[0]];
  const Vec3 proj = p - (p - v0).dot(normal) * normal;
  bool inside = true;
  double best = 0.0;
  Vec3 best_pt = proj;
  for (int k = 0; k < n; ++k) {
    const Vec3& a = verts[ring[k]];
    const Vec3& b = verts[ring[k + 1 == n ? 0 : k + 1]];
    if ((b - a).cross(proj - a).dot(normal) < 0.0) {
      const Vec3 c = closestPointSegment(p, a, b);
      const double d2 = (p - c).squaredNorm();
      if (inside || d2 < best) {
        best = d2;
        best_pt = c;
      }
      inside = false;
    }
  }
  return best_pt;
}

}  // namespace runout::engine
