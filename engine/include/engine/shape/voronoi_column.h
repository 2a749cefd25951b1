// Voronoi sphero-polyhedral grains filling a cylindrical column (PHYSICS.md section 2; method in
// docs/grains.md).
#pragma once

#include <cstdint>
#include <vector>

#include "engine/shape/polyhedron.h"

namespace runout::engine {

/// What to generate: a column of radius `radius` and height `height` standing on z = 0, axis x = y = 0.
/// The caller validates it (d, radius, height > 0; kept_fraction, regularity in [0, 1]; sphero_radius >= 0).
struct VoronoiColumnDef {
  double d = 0.0;              ///< seed lattice spacing, the grain size [m]
  double radius = 0.0;         ///< column radius R [m]
  double height = 0.0;         ///< column height H [m]
  double kept_fraction = 0.0;  ///< fraction of the cells inside the column kept (paper: 0.8)
  double regularity = 0.0;     ///< q in [0, 1]: 1 = regular cubes, 0 = fully jittered seeds
  double sphero_radius = 0.0;  ///< erosion radius r_s [m] (author decks: 0.05 d)
  std::uint64_t seed = 0;      ///< RNG seed of the seed jitter and of the deletion
  double min_width_rel =
      0.25;               ///< a grain thinner than min_width_rel * d (minWidth(core) + 2 r_s) is rejected
  int polygon_sides = 0;  ///< sides of the prism inscribed in the circle; 0 = auto (sagitta <= 0.005 d)
};

/// One grain's geometry in the world frame.
struct VoronoiGrainGeom {
  ConvexPolyhedron cell;  ///< the clipped Voronoi cell: mass and inertia come from it [m]
  ConvexPolyhedron core;  ///< the cell eroded by sphero_radius: the contact core [m]
};

/// The generated grains and the bookkeeping of every cell that did not become one.
/// n_seeds_inside = n_deleted + n_rejected_degenerate + grains.size().
struct VoronoiColumn {
  std::vector<VoronoiGrainGeom> grains;  ///< (ngrain) in increasing seed index
  int n_seeds = 0;                       ///< lattice seeds generated
  int n_seeds_inside = 0;                ///< seeds with x^2 + y^2 <= R^2 and z <= H (others' cells dropped)
  int n_deleted = 0;              ///< round((1 - kept_fraction) n_seeds_inside) cells deleted at random
  int n_rejected_degenerate = 0;  ///< cells or cores empty or invalid, or grains thinner than min_width_rel d
  double prism_volume = 0.0;      ///< volume of the clipping prism [m^3]
  double all_cells_volume = 0.0;  ///< sum over every seed's clipped cell, before dropping [m^3]
  double kept_cells_volume = 0.0;  ///< sum over the grains' cells [m^3]
  int polygon_sides = 0;           ///< sides of the prism actually used
};

/// Smallest n >= 16 with sagitta R (1 - cos(pi / n)) <= 0.005 d.
int autoPolygonSides(double radius, double d);

/// Generates the column: jittered-lattice seeds, their Voronoi cells (CGAL Delaunay neighbours) clipped to
/// the prism, drop of cells seeded outside the cylinder, seeded random deletion, erosion and degenerate
/// rejection. Bitwise reproducible for a given def.
VoronoiColumn generateVoronoiColumn(const VoronoiColumnDef& def);

}  // namespace runout::engine
