// Adding grains to a World: the one place that fills the per-grain arrays and the shape table.
#pragma once

#include "engine/shape/polyhedron.h"
#include "engine/world/world.h"

namespace runout::engine {

/// Append a sphero-polyhedral grain. `core_body` is the core in its principal body frame (origin at
/// the centre of mass); `inertia` the principal moments [kg m^2]. Edges are derived from the faces.
/// Returns the grain index. The world must be of shape kSpheroPolyhedron.
int addPolyGrain(World& world, const ConvexPolyhedron& core_body, double sphero_radius_m, double mass_kg,
                 const Vec3& inertia, const Vec3& x, const Quat& q, double volume_m3);

/// Give back the growth slack of the world's arrays (the add* functions grow them one grain at a time, so a
/// built world holds up to twice its size: 4,428 against ~3,300 B a Voronoi grain, docs/engine.md 17).
/// Values are copied, not changed; for a world that is complete, before a Solver takes it.
void fitWorld(World& world);

/// Fill s.edge again when it was released (a Solver under the patch law frees it: only the feature sum
/// reads it, the patch law has its own edges, 2 B an edge against 8), with what addPolyGrain put there:
/// the edges of each grain's face rings, in the same order. Nothing when s.edge is complete.
void restoreEdges(ShapeTable& shapes);

/// Append a solid sphere of the given radius and density at x. The world must be of shape kSphere.
int addSphereGrain(World& world, double radius_m, double density_kg_m3, const Vec3& x);

/// A box-shaped core of half-extents h, in its own principal frame, as faces CCW from outside.
ConvexPolyhedron boxCore(const Vec3& half_extents);

/// Mass and principal moments of a sphero-box (core half-extents h dilated by r) of density rho,
/// approximated as the solid box of half-extents h + r (tests; Voronoi grains use their cell).
void boxMass(const Vec3& h, double r, double rho, double& mass, Vec3& inertia, double& volume);

/// Append a sphero-box grain (boxCore(h) dilated by r, boxMass of density rho) at x, q. Returns its index.
int addBoxGrain(World& world, const Vec3& h, double sphero_radius_m, double density_kg_m3, const Vec3& x,
                const Quat& q);

}  // namespace runout::engine
