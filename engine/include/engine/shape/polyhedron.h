// Convex polyhedra: the cores of sphero-polyhedral grains and the Voronoi cells they come from.
#pragma once

#include <optional>
#include <vector>

#include "engine/base/math.h"

namespace runout::engine {

/// A convex polyhedron by vertices and faces. Each face lists vertex indices counter-clockwise seen
/// from outside (so the right-hand normal points outwards). Vertices closer than a relative tolerance
/// are welded when polyhedra are built by clipping, so faces have at least 3 distinct vertices.
struct ConvexPolyhedron {
  std::vector<Vec3> vertices;           ///< (nvert) [m]
  std::vector<std::vector<int>> faces;  ///< (nface) x (>=3) vertex indices, CCW from outside
};

/// Volume, centroid and inertia of a solid of unit density.
struct MassProps {
  double volume = 0.0;           ///< [m^3]
  Vec3 centroid = Vec3::Zero();  ///< [m]
  Mat3 inertia = Mat3::Zero();   ///< about the centroid, per unit density [m^5] (times rho -> kg m^2)
};

}  // namespace runout::engine
