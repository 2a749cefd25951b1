// The state a simulation step changes: per-grain arrays (structure of arrays) and the body-frame shape
// table of every sphero-polyhedral grain. Built from a scene definition; see engine/world/solver.h.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "engine/base/math.h"

namespace runout::engine {

/// How grains are modelled. One world holds grains of one model only.
enum class GrainShape { kSpheroPolyhedron, kSphere };

/// Body-frame geometry of all sphero-polyhedral cores, in flat tables. Indices into vert_body /
/// vert_world are global (not per grain), so an edge or face addresses world vertices directly.
struct ShapeTable {
  std::vector<int> vert_begin;  ///< (ngrain+1) first vertex of each grain
  std::vector<int> edge_begin;  ///< (ngrain+1) first edge of each grain
  std::vector<int> face_begin;  ///< (ngrain+1) first face of each grain
  std::vector<Vec3> vert_body;  ///< (nvert) core vertices, body frame [m]
  /// (nedge) global vertex indices, (low, high); empty while a Solver under the patch law holds the world
  /// (it reads only the patch shapes' edges; restoreEdges in world_builder.h fills it again)
  std::vector<std::array<int, 2>> edge;
  std::vector<double> edge_half_len;   ///< (nedge) half the edge length [m]
  std::vector<int> face_vert_begin;    ///< (nface+1) first entry of each face in face_vert
  std::vector<int> face_vert;          ///< face vertex rings, CCW from outside, global indices
  std::vector<Vec3> face_normal_body;  ///< (nface) unit outward normals, body frame

  int vertCount() const { return static_cast<int>(vert_body.size()); }
  /// Also while `edge` is released (edge_half_len is always complete).
  int edgeCount() const { return static_cast<int>(edge_half_len.size()); }
  int faceCount() const { return static_cast<int>(face_normal_body.size()); }
};

/// Per-grain state and constants. Every vector has one entry per grain unless its comment says
/// otherwise.
struct World {
  GrainShape shape = GrainShape::kSphere;

  // constants of each grain
  std::vector<double> mass;          ///< [kg]
  std::vector<double> inv_mass;      ///< [1/kg]
  std::vector<Vec3> inertia;         ///< principal moments, body frame [kg m^2]
  std::vector<double> radius;        ///< spheres: radius; polyhedra: sphero-radius r_s [m]
  std::vector<double> bound_radius;  ///< radius of a ball about the centre holding the whole grain [m]
  std::vector<double> volume;        ///< [m^3]

  // state
  std::vector<Vec3> x;       ///< centre of mass [m]
  std::vector<Vec3> v;       ///< velocity [m/s]
  std::vector<Quat> q;       ///< orientation, body -> world (spheres: kept at identity)
  std::vector<Vec3> L;       ///< angular momentum about the centre, world frame [kg m^2/s]
  std::vector<Vec3> omega;   ///< angular velocity, world frame [1/s] (derived from L and q)
  std::vector<Mat3> rot;     ///< rotation matrix of q, refreshed with the world geometry (polyhedra)
  std::vector<Vec3> force;   ///< accumulated force [N]
  std::vector<Vec3> torque;  ///< accumulated torque about the centre, world frame [N m]

  ShapeTable shapes;               ///< polyhedra only
  std::vector<Vec3> vert_world;    ///< (nvert) world core vertices, refreshed every step [m]
  std::vector<Vec3> normal_world;  ///< (nface) world face normals, refreshed every step (keep_normal_world)
  /// false: normal_world is empty and not refreshed, its readers pose a normal from `rot` where they read it
  /// (a Solver under the patch law: 24 B a face, ~340 B a Voronoi grain; the same expression, the same bits)
  bool keep_normal_world = true;

  int size() const { return static_cast<int>(mass.size()); }
};

/// Grain kinetic energy: translational and rotational parts [J].
struct KineticEnergy {
  double translational = 0.0;
  double rotational = 0.0;
  double total() const { return translational + rotational; }
};

/// Sum of 1/2 m v^2 and 1/2 omega . L over all grains.
KineticEnergy kineticEnergy(const World& world);

/// Gravitational potential energy sum m g z [J] (floor at z = 0).
double potentialEnergy(const World& world);

/// Recompute omega (world frame) from L and the rotation matrices `rot` for every grain.
void updateAngularVelocity(World& world);

/// Recompute `rot`, world vertices and face normals of every polyhedral grain from x and q.
void updateWorldGeometry(World& world);

/// updateAngularVelocity for grain i alone (rot sized already for polyhedra); the solver's parallel loops
/// call it per grain, so a grain gets the same bits on any thread count.
void updateGrainAngularVelocity(World& world, int i);

/// updateWorldGeometry for grain i alone (rot, vert_world, normal_world sized already).
void updateGrainGeometry(World& world, int i);

}  // namespace runout::engine
