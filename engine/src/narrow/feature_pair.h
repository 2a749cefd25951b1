// Closest points of one feature pair (edge-edge, vertex-face, face-vertex) of two sphero-polyhedral
// cores, with the cheap lower bounds that let callers skip most listed pairs: the bounding spheres of two
// edges, the plane of a face.
#pragma once

#include <cmath>
#include <cstdint>

#include "engine/world/world.h"
#include "narrow/distance.h"

namespace runout::engine {

/// Kinds of feature pair; the value is stored in lists and keys, so never renumber.
enum FeaturePairType : std::uint8_t { kEdgeEdge = 0, kVertexFace = 1, kFaceVertex = 2 };

/// Closest points ca (on grain A's feature fa) and cb (on B's fb) of a feature pair, addressed by global
/// indices into the shape table (edges, vertices, faces by type). Returns false, leaving ca and cb
/// unset, when a bound already shows the two features are at least `r` apart [m]; then `lower` is that
/// bound (a lower bound of the features' distance, at least r up to round-off). When it returns true,
/// `parallel` is set for an edge pair that took closestSegmentSegment's near-parallel branch (whose
/// |cb - ca| may exceed the edges' distance), else left as it was. The contact loop's clear bounds use both
/// (ContactStore::feat_clear); the plain form below is the same operations.
[[gnu::always_inline]] inline bool featureClosestPoints(const ShapeTable& s, const Vec3* vw, const Vec3* nw,
                                                        std::uint8_t type, int fa, int fb, double r, Vec3& ca,
                                                        Vec3& cb, double& lower, bool& parallel) {
  switch (type) {
    case kEdgeEdge: {
      const auto& e1 = s.edge[fa];
      const auto& e2 = s.edge[fb];
      const double half = s.edge_half_len[fa] + s.edge_half_len[fb];
      const double reach = half + r;
      // Each edge lies within its half length of its midpoint: the distance is at least the midpoints'
      // distance less both half lengths.
      const double m2 = (vw[e1[0]] + vw[e1[1]] - vw[e2[0]] - vw[e2[1]]).squaredNorm();
      if (m2 >= 4.0 * reach * reach) {
        lower = 0.5 * std::sqrt(m2) - half;
        return false;
      }
      closestSegmentSegment(vw[e1[0]], vw[e1[1]], vw[e2[0]], vw[e2[1]], ca, cb, parallel);
      return true;
    }
    case kVertexFace: {
      const int r0 = s.face_vert_begin[fb];
      ca = vw[fa];
      // The distance to a polygon is at least the distance to its plane.
      const double h = (ca - vw[s.face_vert[r0]]).dot(nw[fb]);
      if (h * h >= r * r) {
        lower = std::abs(h);
        return false;
      }
      cb = closestPointPolygon(ca, vw, &s.face_vert[r0], s.face_vert_begin[fb + 1] - r0, nw[fb]);
      return true;
    }
    default: {
      const int r0 = s.face_vert_begin[fa];
      cb = vw[fb];
      const double h = (cb - vw[s.face_vert[r0]]).dot(nw[fa]);
      if (h * h >= r * r) {
        lower = std::abs(h);
        return false;
      }
      ca = closestPointPolygon(cb, vw, &s.face_vert[r0], s.face_vert_begin[fa + 1] - r0, nw[fa]);
      return true;
    }
  }
}

[[gnu::always_inline]] inline bool featureClosestPoints(const ShapeTable& s, const Vec3* vw, const Vec3* nw,
                                                        std::uint8_t type, int fa, int fb, double r, Vec3& ca,
                                                        Vec3& cb) {
  double lower;
  bool parallel = false;
  return featureClosestPoints(s, vw, nw, type, fa, fb, r, ca, cb, lower, parallel);
}

}  // namespace runout::engine
