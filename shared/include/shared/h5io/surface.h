// The visual surface of sphero-polyhedral grains, for ParaView: each grain drawn as the sharp-edged
// polyhedron whose faces are the core's faces moved out by the sphero-radius r_s. For a Voronoi grain that
// is the Voronoi cell it was eroded from (PHYSICS.md 2), so the drawing fills the column the way the
// tessellation did; it differs from the true rounded grain only by the rounding of edges and corners.
// Faces are fan-triangulated (they are convex), which ParaView's XDMF reader shows as a Triangle
// topology; the triangles never change, only the points move with the grains.
#pragma once

#include <cstdint>
#include <vector>

#include "shared/h5io/results.h"

namespace runout::h5io {

/// The fixed part of the surface mesh: V points (one per core vertex, in the grain table's order) and T
/// triangles.
struct SurfaceTopology {
  std::vector<double> points_body_m;         ///< (V x 3) surface points, body frame of their grain [m]
  std::vector<std::int64_t> point_grain;     ///< (V) grain (index) of each point
  std::vector<std::int64_t> triangles;       ///< (T x 3) point indices, counter-clockwise from outside
  std::vector<std::int64_t> triangle_grain;  ///< (T) grain (index) of each triangle

  std::size_t triangleCount() const { return triangle_grain.size(); }
};

/// Build the topology from the grain table. A core vertex p with adjacent face normals n_f moves to
/// p + w with n_f . w = r_s for each of its faces (least squares when more than three faces meet);
/// where those normals are nearly parallel (a sliver face) the offset falls back to r_s times their mean
/// direction, and it is never longer than 4 r_s. Empty for spheres.
SurfaceTopology surfaceTopology(const GrainTable& grains);

/// World-frame surface points of one snapshot: x_k + R(q_k) * points_body for every point of grain k.
std::vector<double> surfacePoints(const SurfaceTopology& topology, const Snapshot& snapshot);

}  // namespace runout::h5io
