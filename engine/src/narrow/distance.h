// Closest points between the features of sphero-polyhedral cores: segment-segment and point-polygon.
// Both are continuous functions of the configuration (distances between closed sets), which is what
// makes the summed feature-pair potential of Galindo-Torres et al. (2010) conservative. Inline: these
// run in the innermost contact loop.
#pragma once

#include <algorithm>
#include <cmath>

#include "engine/base/math.h"

namespace runout::engine {

/// Closest point on segment [a,b] to p.
inline Vec3 closestPointSegment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 1e-300) return a;
  return a + std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) * ab;
}

/// Two edges whose directions satisfy sin^2(angle) below this are treated as parallel (relative to the
/// edge lengths, so the test is scale free). 1e-10 is an angle of 1e-5 rad.
inline constexpr double kParallelSin2 = 1e-10;

/// Closest points ca on segment [p0,p1] and cb on [q0,q1]. Parallel (and near-parallel) segments
/// get the middle of their overlap, so aligned edges push through the centre of the shared part
/// instead of an arbitrary end. Zero-length segments are handled as points. `parallel` is set when the
/// near-parallel branch was taken (then |cb - ca| may exceed the segments' distance:
/// segmentDistanceLowerBound), else left as it was.
[[gnu::always_inline]] inline void closestSegmentSegment(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                                         const Vec3& q1, Vec3& ca, Vec3& cb, bool& parallel) {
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
        parallel = true;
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

/// closestSegmentSegment without the branch flag (the same operations: the same bits).
[[gnu::always_inline]] inline void closestSegmentSegment(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                                         const Vec3& q1, Vec3& ca, Vec3& cb) {
  bool parallel = false;
  closestSegmentSegment(p0, p1, q0, q1, ca, cb, parallel);
}

/// A lower bound of the distance between segments [p0,p1] and [q0,q1] (the smallest |x - y| over x on one and
/// y on the other), for the Verlet lists' d0. closestSegmentSegment() does not always give that distance:
/// for near-parallel segments (kParallelSin2) it takes the middle of the overlap, which is up to about
/// (overlap length) x angle farther apart than the closest pair (1e-8 m for 1 mm edges at 1e-5 rad). A
/// list that stored that distance as d0 then skipped edge pairs that had come into contact: a cubic lattice
/// of sphero-cubes, whose neighbour edges start parallel and tilt apart by less than the threshold, lost
/// springs of 5e-10 m overlap (docs/engine.md 3). The closest-pair distance is 1-Lipschitz in the vertex
/// motion, which is what the list's skip test d0 - motion >= r_sum needs, and the middle-of-overlap
/// distance the contact loop evaluates is never below it.
///
/// `ca`, `cb`: closestSegmentSegment's pair for these segments. Non-parallel, that pair is the closest one
/// and its distance is returned (the same bits as |cb - ca|). Near-parallel, the closest pair is either an
/// endpoint and its nearest point on the other segment (four candidates) or, where the closest points of
/// the two lines lie on both segments, that interior pair, whose distance is at least the lines' distance
/// |r.(u x v)| / |u x v|; the bound is the smallest of these and |cb - ca|. Rejected: sampling the overlap,
/// which is neither a bound nor cheap.
[[gnu::always_inline]] inline double segmentDistanceLowerBound(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                                               const Vec3& q1, const Vec3& ca,
                                                               const Vec3& cb) {
  const double d2_pair = (cb - ca).squaredNorm();
  const Vec3 u = p1 - p0;
  const Vec3 v = q1 - q0;
  const double a = u.squaredNorm();
  const double e = v.squaredNorm();
  const double b = u.dot(v);
  if (a * e - b * b > kParallelSin2 * a * e) return std::sqrt(d2_pair);  // the branch that is exact
  double d2 = d2_pair;
  d2 = std::min(d2, (p0 - closestPointSegment(p0, q0, q1)).squaredNorm());
  d2 = std::min(d2, (p1 - closestPointSegment(p1, q0, q1)).squaredNorm());
  d2 = std::min(d2, (q0 - closestPointSegment(q0, p0, p1)).squaredNorm());
  d2 = std::min(d2, (q1 - closestPointSegment(q1, p0, p1)).squaredNorm());
  double d = std::sqrt(d2);
  // The interior candidate exists only where the lines' closest points lie on both segments (else two
  // coplanar edges, whose lines cross metres away, would get a bound of 0 and never be skipped). Their
  // parameters are ill-conditioned here, but an error of 1e-16 / sin^2 in them only matters within that of
  // a segment end, where the end candidates above are as close.
  const double denom = a * e - b * b;
  if (denom > 0.0) {
    const Vec3 r = p0 - q0;
    const double c = u.dot(r), f = v.dot(r);
    const double s = (b * f - c * e) / denom, t = (a * f - b * c) / denom;
    const Vec3 n = u.cross(v);
    const double n2 = n.squaredNorm();
    if (s >= 0.0 && s <= 1.0 && t >= 0.0 && t <= 1.0 && n2 > 0.0)
      d = std::min(d, std::abs(r.dot(n)) / std::sqrt(n2));
  }
  return d;
}

/// Closest point to p on a closed convex planar polygon given by a ring of global vertex indices into
/// `verts` and its unit normal. Inside the polygon this is the projection; outside, the nearest point
/// on the edges whose inside test failed (for a convex polygon the nearest point lies on one of them).
/// `Index`: int (the ShapeTable's global rings) or PatchVertIndex (the patch law's local ones).
template <class Index>
[[gnu::always_inline]] inline Vec3 closestPointPolygon(const Vec3& p, const Vec3* verts, const Index* ring,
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
