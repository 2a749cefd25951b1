#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "engine/shape/polyhedron_ops.h"
#include "engine/shape/voronoi_column.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;  // the paper's grain size [m]

VoronoiColumnDef columnDef(double radius_rel, double height_rel, std::uint64_t seed) {
  VoronoiColumnDef def;
  def.d = kD;
  def.radius = radius_rel * kD;
  def.height = height_rel * kD;
  def.kept_fraction = 0.8;
  def.regularity = 0.0;
  def.sphero_radius = 0.05 * kD;
  def.seed = seed;
  return def;
}

std::vector<std::pair<int, int>> edgesOf(const ConvexPolyhedron& p) {
  std::vector<std::pair<int, int>> edges;
  for (const auto& f : p.faces) {
    for (std::size_t k = 0; k < f.size(); ++k) {
      const int a = f[k];
      const int b = f[(k + 1) % f.size()];
      if (a < b) edges.emplace_back(a, b);
    }
  }
  return edges;
}

// Separating-axis test (face normals of both, cross products of edge pairs): exact for convex polyhedra.
bool interiorsOverlap(const ConvexPolyhedron& a, const ConvexPolyhedron& b, double tol) {
  std::vector<Vec3> axes;
  for (const Plane& p : facePlanes(a)) axes.push_back(p.n);
  for (const Plane& p : facePlanes(b)) axes.push_back(p.n);
  for (const auto& [a0, a1] : edgesOf(a)) {
    for (const auto& [b0, b1] : edgesOf(b)) {
      const Vec3 n = (a.vertices[a1] - a.vertices[a0]).cross(b.vertices[b1] - b.vertices[b0]);
      if (n.norm() > 1e-12 * kD * kD) axes.push_back(n.normalized());
    }
  }
  for (const Vec3& n : axes) {
    double a_lo = 1e300, a_hi = -1e300, b_lo = 1e300, b_hi = -1e300;
    for (const Vec3& v : a.vertices) a_lo = std::min(a_lo, n.dot(v)), a_hi = std::max(a_hi, n.dot(v));
    for (const Vec3& v : b.vertices) b_lo = std::min(b_lo, n.dot(v)), b_hi = std::max(b_hi, n.dot(v));
    if (a_hi <= b_lo + tol || b_hi <= a_lo + tol) return false;
  }
  return true;
}

TEST(VoronoiColumn, CellsTileThePrism) {
  const VoronoiColumnDef def = columnDef(3.0, 4.0, 11);
  const VoronoiColumn col = generateVoronoiColumn(def);
  const int n = def.polygon_sides > 0 ? def.polygon_sides : col.polygon_sides;
  EXPECT_NEAR(col.prism_volume, 0.5 * n * def.radius * def.radius * std::sin(2 * kPi / n) * def.height,
              1e-15 * col.prism_volume);
  EXPECT_NEAR(col.all_cells_volume, col.prism_volume, 1e-9 * col.prism_volume);
  double kept = 0.0;
  for (const VoronoiGrainGeom& g : col.grains) {
    EXPECT_TRUE(isConvexValid(g.cell, 1e-7));
    EXPECT_TRUE(isConvexValid(g.core, 1e-7));
    kept += massProperties(g.cell).volume;
  }
  EXPECT_NEAR(kept, col.kept_cells_volume, 1e-12 * kept);
  EXPECT_EQ(col.n_seeds, 6 * 6 * 4);
  EXPECT_EQ(col.n_seeds_inside,
            col.n_deleted + col.n_rejected_degenerate + static_cast<int>(col.grains.size()));
  EXPECT_EQ(col.n_deleted, std::lround(0.2 * col.n_seeds_inside));
  EXPECT_LT(col.n_seeds_inside, col.n_seeds);
  EXPECT_GT(col.grains.size(), 50u);
}

TEST(VoronoiColumn, KeptCellsDoNotOverlap) {
  VoronoiColumnDef def = columnDef(2.0, 2.0, 5);
  def.kept_fraction = 1.0;
  const VoronoiColumn col = generateVoronoiColumn(def);
  ASSERT_GT(col.grains.size(), 15u);
  const ConvexPolyhedron a = makeBox(Vec3::Zero(), Vec3::Constant(kD));
  const ConvexPolyhedron b = makeBox(Vec3::Constant(0.9 * kD), Vec3::Constant(2 * kD));
  ASSERT_TRUE(interiorsOverlap(a, b, 1e-9 * kD));  // the checker itself can see an overlap
  int touching = 0;
  for (std::size_t i = 0; i < col.grains.size(); ++i) {
    for (std::size_t j = i + 1; j < col.grains.size(); ++j) {
      EXPECT_FALSE(interiorsOverlap(col.grains[i].cell, col.grains[j].cell, 1e-9 * kD)) << i << " " << j;
      // Neighbours share a face: overlap appears as soon as they are pushed together a little.
      ConvexPolyhedron shifted = col.grains[j].cell;
      const Vec3 towards = (massProperties(col.grains[i].cell).centroid - massProperties(shifted).centroid);
      for (Vec3& v : shifted.vertices) v += 0.01 * towards;
      touching += interiorsOverlap(col.grains[i].cell, shifted, 1e-9 * kD);
    }
  }
  EXPECT_GT(touching, static_cast<int>(col.grains.size()));
}

TEST(VoronoiColumn, RegularLatticeGivesCubes) {
  VoronoiColumnDef def = columnDef(3.0, 3.0, 1);
  def.regularity = 1.0;
  def.kept_fraction = 1.0;
  const VoronoiColumn col = generateVoronoiColumn(def);
  EXPECT_NEAR(col.all_cells_volume, col.prism_volume, 1e-9 * col.prism_volume);
  int interior = 0;
  for (const VoronoiGrainGeom& g : col.grains) {
    const bool inside = std::all_of(g.cell.vertices.begin(), g.cell.vertices.end(),
                                    [](const Vec3& v) { return v.head<2>().norm() < 2.9 * kD; });
    if (!inside) continue;
    ++interior;
    EXPECT_EQ(g.cell.vertices.size(), 8u);
    EXPECT_EQ(g.cell.faces.size(), 6u);
    const MassProps m = massProperties(g.cell);
    EXPECT_NEAR(m.volume, kD * kD * kD, 1e-12 * kD * kD * kD);
    // Cube centred on its lattice cell: the seed convention corner + d q / 2 with q = 1.
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(std::fmod(m.centroid[k] / kD + 10.0, 1.0), 0.5, 1e-9);
    }
    EXPECT_NEAR(massProperties(g.core).volume, std::pow(0.9 * kD, 3), 1e-12 * kD * kD * kD);
  }
  EXPECT_EQ(interior, 16 * 3);  // the 4 x 4 lattice cells within [-2d, 2d]^2 in each of 3 layers
}

TEST(VoronoiColumn, SameSeedSameGrainsOtherSeedOther) {
  const VoronoiColumn a = generateVoronoiColumn(columnDef(2.5, 3.0, 42));
  const VoronoiColumn b = generateVoronoiColumn(columnDef(2.5, 3.0, 42));
  const VoronoiColumn c = generateVoronoiColumn(columnDef(2.5, 3.0, 43));
  ASSERT_EQ(a.grains.size(), b.grains.size());
  for (std::size_t i = 0; i < a.grains.size(); ++i) {
    EXPECT_EQ(a.grains[i].cell.faces, b.grains[i].cell.faces);
    EXPECT_EQ(a.grains[i].core.faces, b.grains[i].core.faces);
    ASSERT_EQ(a.grains[i].core.vertices.size(), b.grains[i].core.vertices.size());
    for (std::size_t k = 0; k < a.grains[i].core.vertices.size(); ++k) {
      EXPECT_EQ(a.grains[i].core.vertices[k], b.grains[i].core.vertices[k]);  // bitwise
    }
  }
  EXPECT_EQ(a.all_cells_volume, b.all_cells_volume);
  bool differs = a.grains.size() != c.grains.size();
  for (std::size_t i = 0; !differs && i < a.grains.size(); ++i) {
    differs = a.grains[i].cell.vertices != c.grains[i].cell.vertices;
  }
  EXPECT_TRUE(differs);
}

TEST(VoronoiColumn, ErodeThenDilateCellGivesItBack) {
  const VoronoiColumnDef def = columnDef(3.0, 3.0, 9);
  const VoronoiColumn col = generateVoronoiColumn(def);
  int tested = 0;
  for (const VoronoiGrainGeom& g : col.grains) {
    if (g.core.faces.size() != g.cell.faces.size()) continue;  // a face vanished: not invertible
    ++tested;
    const auto back = dilateSharp(g.core, def.sphero_radius);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->vertices.size(), g.cell.vertices.size());
    for (const Vec3& v : g.cell.vertices) {
      double nearest = 1e300;
      for (const Vec3& w : back->vertices) nearest = std::min(nearest, (v - w).norm());
      EXPECT_LE(nearest, 1e-9 * kD);
    }
  }
  EXPECT_GT(tested, static_cast<int>(col.grains.size()) / 4);
}

TEST(VoronoiColumn, SliverCellsAreRejectedAndCounted) {
  // A column 0.2 d tall: every grain is 0.2 d thick (core 0.1 d + 2 r_s), below min_width_rel = 0.25. (Only
  // seeds below 0.2 d are inside it, hence the wide column.)
  VoronoiColumnDef def = columnDef(7.0, 0.2, 3);
  VoronoiColumn col = generateVoronoiColumn(def);
  EXPECT_TRUE(col.grains.empty());
  EXPECT_GT(col.n_rejected_degenerate, 10);
  EXPECT_EQ(col.n_rejected_degenerate, col.n_seeds_inside - col.n_deleted);
  // Eroded by more than its half-thickness (0.04 d): the core is empty, whatever the width rule.
  def.height = 0.08 * kD;
  def.min_width_rel = 0.0;
  col = generateVoronoiColumn(def);
  EXPECT_TRUE(col.grains.empty());
  EXPECT_GT(col.n_rejected_degenerate, 0);
  EXPECT_EQ(col.n_rejected_degenerate, col.n_seeds_inside - col.n_deleted);
  // The 0.2 d slab with a laxer width rule keeps most cells: the rule, not the slab, rejected them.
  def.height = 0.2 * kD;
  def.min_width_rel = 0.15;
  col = generateVoronoiColumn(def);
  EXPECT_GT(col.grains.size(), static_cast<std::size_t>(col.n_rejected_degenerate));
  for (const VoronoiGrainGeom& g : col.grains) EXPECT_GE(minWidth(g.core) + 2 * def.sphero_radius, 0.15 * kD);
}

TEST(VoronoiColumn, AutoPolygonSidesMeetsSagitta) {
  EXPECT_EQ(autoPolygonSides(0.1 * kD, kD), 16);
  for (double r_rel : {2.0, 5.0, 30.0}) {
    const int n = autoPolygonSides(r_rel * kD, kD);
    EXPECT_LE(r_rel * (1 - std::cos(kPi / n)), 0.005 + 1e-15);
    EXPECT_GT(r_rel * (1 - std::cos(kPi / (n - 1))), 0.005);
  }
  VoronoiColumnDef def = columnDef(2.0, 1.0, 1);
  def.polygon_sides = 6;
  EXPECT_EQ(generateVoronoiColumn(def).polygon_sides, 6);
}

}  // namespace
}  // namespace runout::engine
