// Closest point of a sphero-polyhedral grain's convex core to a point outside it: a rough floor's fixed
// sphere against a Voronoi grain (contact/rough_floor_contacts.cpp, docs/engine.md 7.1). Exact: the
// distance from a point to a closed convex set, a continuous function of the configuration, so the one
// contact it gives is conservative like the feature pairs (narrow/distance.h).
#pragma once

#include <cmath>

#include "engine/world/world.h"
#include "narrow/distance.h"

namespace runout::engine {

/// What closestPointCore found.
enum class PointCore {
  kApart,   ///< the core is at least `r` from the point (the closest point is not computed)
  kNear,    ///< closer than `r`: the closest point and its distance are set
  kInside,  ///< the point is in the core or on its surface: there is no normal (a failed contact)
};

/// Closest point `p` of grain g's core (world vertices `vw`, the world normals of g's own faces `nw_g`,
/// indexed from its first face: w.normal_world + s.face_begin[g], or posed by the caller) to `c`, and its
/// distance `dist`, when that distance is below `r` [m].
///
/// For c outside the core the closest point p lies on a face k whose plane c is in front of: c - p is in
/// the normal cone at p, c - p = sum_k l_k n_k with l_k >= 0 over the faces through p, so
/// |c - p|^2 = sum_k l_k (c - p).n_k > 0 makes (c - p).n_k > 0 for one of them, and that is the signed
/// height of c over face k. So the minimum of closestPointPolygon (the projection when it falls inside the
/// face, else the nearest point of its edges) over the front faces is the exact closest point; a face
/// behind c cannot hold it. And the core lies behind every face plane, so the distance is at least the
/// largest height: one face at height >= r rejects the site before any polygon is measured (most of the
/// few sites forEachNear offers). Ties (p on an edge, found from both faces) keep the first face in order,
/// so the result is the same on any thread count. Rejected: GJK, iterative and no faster for a point
/// against ~15 faces; the MechSys vertex-face/edge sum (contact/rough_floor_contacts.h says why).
[[gnu::always_inline]] inline PointCore closestPointCore(const ShapeTable& s, const Vec3* vw,
                                                         const Vec3* nw_g, int g, const Vec3& c, double r,
                                                         Vec3& p, double& dist) {
  const int f0 = s.face_begin[g], f1 = s.face_begin[g + 1];
  bool front = false;
  for (int f = f0; f < f1; ++f) {
    const double h = (c - vw[s.face_vert[s.face_vert_begin[f]]]).dot(nw_g[f - f0]);
    if (h >= r) return PointCore::kApart;
    front = front || h > 0.0;
  }
  if (!front) return PointCore::kInside;
  double best = 0.0;
  bool found = false;
  for (int f = f0; f < f1; ++f) {
    const int r0 = s.face_vert_begin[f];
    if ((c - vw[s.face_vert[r0]]).dot(nw_g[f - f0]) <= 0.0) continue;
    const Vec3 q = closestPointPolygon(c, vw, &s.face_vert[r0], s.face_vert_begin[f + 1] - r0, nw_g[f - f0]);
    const double d2 = (c - q).squaredNorm();
    if (!found || d2 < best) {
      best = d2;
      p = q;
      found = true;
    }
  }
  if (best >= r * r) return PointCore::kApart;
  dist = std::sqrt(best);
  return dist > 0.0 ? PointCore::kNear : PointCore::kInside;
}

}  // namespace runout::engine
