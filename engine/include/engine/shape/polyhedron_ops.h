// Operations on convex polyhedra: clipping by half-spaces, face planes, exact mass properties,
// erosion and sharp dilation by a sphero-radius, the Steiner volume of core (+) ball, validity checks and
// the principal-axis body frame of a grain.
#pragma once

#include <optional>
#include <vector>

#include "engine/base/math.h"
#include "engine/shape/polyhedron.h"

namespace runout::engine {

/// The closed half-space {x : n.x <= c}.
struct Plane {
  Vec3 n = Vec3::UnitZ();  ///< unit outward normal
  double c = 0.0;          ///< offset along n [m]
};

/// Relative tolerance of clipping, as a fraction of the clipped polyhedron's bounding-box diagonal: a vertex
/// this close to the plane counts as on it, and new cap vertices this close to each other are welded.
inline constexpr double kClipTolRel = 1e-9;

/// The axis-aligned box [lo, hi] (lo < hi componentwise) [m], faces CCW from outside.
ConvexPolyhedron makeBox(const Vec3& lo, const Vec3& hi);

/// The part of `poly` inside `plane`. Vertices within kClipTolRel (relative to poly's size) of the plane
/// count as on it, so a plane through a vertex, an edge or a face leaves poly unchanged; near-coincident new
/// vertices are welded and faces left with fewer than 3 distinct vertices or zero area are dropped.
/// nullopt when nothing of positive volume is left.
std::optional<ConvexPolyhedron> clipByPlane(const ConvexPolyhedron& poly, const Plane& plane);

/// The part of `poly` inside all `planes`, clipped in the given order with the tolerance of clipByPlane taken
/// relative to poly's size (not to the shrinking intermediate). Cheaper than repeated clipByPlane calls.
std::optional<ConvexPolyhedron> clipByPlanes(const ConvexPolyhedron& poly, const std::vector<Plane>& planes);

/// One outward plane per face, in face order; normals by Newell's method (robust for nearly collinear
/// leading edges), offset through the mean of the face's vertices.
std::vector<Plane> facePlanes(const ConvexPolyhedron& poly);

/// Exact volume, centroid and inertia (unit density, about the centroid) by the divergence theorem over a fan
/// triangulation of the faces (tetrahedra from the vertex mean).
MassProps massProperties(const ConvexPolyhedron& poly);

/// Core of a sphero-polyhedron: every face half-space moved inward by r [m], intersected (faces may vanish).
/// nullopt when the core is empty or flat. O(F (V + F)) by successive clipping.
std::optional<ConvexPolyhedron> erode(const ConvexPolyhedron& poly, double r);

/// Intersection of the face half-spaces moved outward by r [m]; the inverse of erode when no face vanished
/// there. nullopt if the result is unbounded (a face plane set that does not close).
std::optional<ConvexPolyhedron> dilateSharp(const ConvexPolyhedron& poly, double r);

/// Thickness for sliver detection [m]: the smallest extent of poly along any of its face normals.
double minWidth(const ConvexPolyhedron& poly);

/// Exact volume of core (+) ball(r) [m^3] by the Steiner formula
/// V + S r + (sum_e L_e (pi - dihedral_e) / 2) r^2 + 4/3 pi r^3 (dihedral_e: interior angle at edge e).
double spheroVolume(const ConvexPolyhedron& core, double r);

/// True when poly is a closed convex polyhedron: at least 4 vertices and faces, every face planar and with
/// distinct vertices, every vertex on or behind every face plane, each edge shared by exactly two faces in
/// opposite directions (consistent outward orientation), all vertices used, V - E + F = 2 and positive
/// volume. Distances are compared with tol_rel times the bounding-box diagonal.
bool isConvexValid(const ConvexPolyhedron& poly, double tol_rel);

/// A grain in its principal-axis body frame: world point = position + orientation * body point.
struct BodyFrameGrain {
  ConvexPolyhedron core_body;             ///< core vertices in the body frame [m], origin at the centroid
  Vec3 position = Vec3::Zero();           ///< centroid of the mass shape, world frame [m]
  Quat orientation = Quat::Identity();    ///< body -> world rotation (columns: principal axes)
  double volume = 0.0;                    ///< volume of the mass shape [m^3]
  Vec3 principal_inertia = Vec3::Zero();  ///< ascending principal moments per unit density [m^5]
};

/// Body frame of a grain whose mass and inertia are those of mass_shape (world frame) and whose contact core
/// is core_world: principal axes of mass_shape's inertia (ascending moments, right-handed), core expressed in
/// them.
BodyFrameGrain toBodyFrame(const ConvexPolyhedron& mass_shape, const ConvexPolyhedron& core_world);

}  // namespace runout::engine
