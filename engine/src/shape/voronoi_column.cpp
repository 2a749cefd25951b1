// The only translation unit that sees CGAL: it is used for the Delaunay neighbours of the seeds, everything
// else is plain clipping (polyhedron_ops).
#include "engine/shape/voronoi_column.h"

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <thread>
#include <utility>

#include "engine/base/assert.h"
#include "engine/base/math.h"
#include "engine/shape/polyhedron_ops.h"

namespace runout::engine {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<int, Kernel>;
using Tds = CGAL::Triangulation_data_structure_3<VertexBase>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, Tds>;

/// Sagitta allowed between the inscribed prism and the circle, as a fraction of d.
constexpr double kMaxSagittaRel = 0.005;
constexpr int kMinPolygonSides = 16;
/// Validity tolerance of cells and cores, relative to their size. Looser than kClipTolRel because a vertex
/// kept "on" a plane may sit up to the clip tolerance off it, once per clip.
constexpr double kValidTolRel = 1e-7;
/// Margin of a cell's starting box beyond its Voronoi vertices, relative to d.
constexpr double kBoxMarginRel = 0.01;
/// Most threads the cell stage uses.
constexpr std::size_t kMaxThreads = 16;

/// Uniform double in [0, 1) from the top 53 bits: unlike std::uniform_real_distribution, the same on every
/// standard library.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// What the Delaunay triangulation tells about each seed's Voronoi cell.
struct DelaunayInfo {
  std::vector<std::vector<int>> neighbours;  ///< (nseed) x (nneighbour) seed indices
  std::vector<Vec3> lo;                      ///< (nseed) bounding box of the cell's Voronoi vertices [m]
  std::vector<Vec3> hi;                      ///< (nseed) [m]
  std::vector<char> bounded;                 ///< (nseed) 0 for hull seeds (an infinite Delaunay cell)
};

/// Delaunay neighbours of every seed, and the bounding box of its Voronoi vertices (the circumcentres of its
/// tetrahedra; a bounded cell is their convex hull), by CGAL.
DelaunayInfo delaunayInfo(const std::vector<Vec3>& seeds) {
  std::vector<std::pair<Kernel::Point_3, int>> points;
  points.reserve(seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    points.emplace_back(Kernel::Point_3(seeds[i].x(), seeds[i].y(), seeds[i].z()), static_cast<int>(i));
  }
  const Delaunay dt(points.begin(), points.end());
  DelaunayInfo info;
  info.neighbours.resize(seeds.size());
  for (auto e = dt.finite_edges_begin(); e != dt.finite_edges_end(); ++e) {
    const int a = e->first->vertex(e->second)->info();
    const int b = e->first->vertex(e->third)->info();
    info.neighbours[a].push_back(b);
    info.neighbours[b].push_back(a);
  }
  info.lo.assign(seeds.size(), Vec3::Constant(std::numeric_limits<double>::infinity()));
  info.hi.assign(seeds.size(), Vec3::Constant(-std::numeric_limits<double>::infinity()));
  info.bounded.assign(seeds.size(), dt.dimension() == 3 ? 1 : 0);
  if (dt.dimension() < 3) return info;
  for (auto c = dt.all_cells_begin(); c != dt.all_cells_end(); ++c) {
    if (dt.is_infinite(c)) {
      for (int k = 0; k < 4; ++k) {
        if (!dt.is_infinite(c->vertex(k))) info.bounded[c->vertex(k)->info()] = 0;
      }
      continue;
    }
    const Kernel::Point_3 p = CGAL::circumcenter(c->vertex(0)->point(), c->vertex(1)->point(),
                                                 c->vertex(2)->point(), c->vertex(3)->point());
    const Vec3 centre(p.x(), p.y(), p.z());
    for (int k = 0; k < 4; ++k) {
      const int i = c->vertex(k)->info();
      info.lo[i] = info.lo[i].cwiseMin(centre);
      info.hi[i] = info.hi[i].cwiseMax(centre);
    }
  }
  return info;
}

/// Upper bound of n.x - c over the box [lo, hi]; <= 0 means the plane cannot cut the box.
double boxExcess(const Plane& p, const Vec3& lo, const Vec3& hi) {
  double m = -p.c;
  for (int k = 0; k < 3; ++k) m += p.n[k] * (p.n[k] > 0.0 ? hi[k] : lo[k]);
  return m;
}

/// Voronoi cell of seed i within the box [box_lo, box_hi], clipped by the prism's side planes.
std::optional<ConvexPolyhedron> clippedCell(int i, const std::vector<Vec3>& seeds, const DelaunayInfo& dt,
                                            const Vec3& box_lo, const Vec3& box_hi,
                                            const std::vector<Plane>& sides, double d) {
  const Vec3& s = seeds[i];
  // Start from a box that holds the cell. Every point lies within sqrt(3) d of the seed of its own lattice
  // cell, so no cell reaches beyond +-2 d of its seed: this bounds the cells of hull seeds without ghost
  // seeds. A bounded cell is the hull of its Voronoi vertices, so their box (with a margin against rounding)
  // is tighter and saves clipping work.
  Vec3 lo = s - Vec3::Constant(2.0 * d);
  Vec3 hi = s + Vec3::Constant(2.0 * d);
  if (dt.bounded[i]) {
    lo = lo.cwiseMax(dt.lo[i] - Vec3::Constant(kBoxMarginRel * d));
    hi = hi.cwiseMin(dt.hi[i] + Vec3::Constant(kBoxMarginRel * d));
  }
  lo = lo.cwiseMax(box_lo);
  hi = hi.cwiseMin(box_hi);
  if ((hi - lo).minCoeff() <= 0.0) return std::nullopt;
  std::vector<int> neighbours = dt.neighbours[i];
  // Nearest first: the face neighbours cut first, and the bisectors through the corners of an already
  // finished cell (cospherical seeds, e.g. q = 1) then find nothing to cut.
  std::sort(neighbours.begin(), neighbours.end(), [&](int a, int b) {
    const double da = (seeds[a] - s).squaredNorm();
    const double db = (seeds[b] - s).squaredNorm();
    return da != db ? da < db : a < b;
  });
  std::vector<Plane> planes;
  planes.reserve(neighbours.size() + 4);
  for (int j : neighbours) {
    const Vec3 n = (seeds[j] - s).normalized();
    planes.push_back({n, n.dot(0.5 * (s + seeds[j]))});
  }
  for (const Plane& side : sides) {
    if (boxExcess(side, lo, hi) > 0.0) planes.push_back(side);
  }
  return clipByPlanes(makeBox(lo, hi), planes);
}

/// What the parallel stage computes for one seed.
struct SeedResult {
  std::optional<ConvexPolyhedron> cell;  ///< clipped Voronoi cell, nullopt if empty
  std::optional<ConvexPolyhedron> core;  ///< accepted core of a wanted cell, nullopt if rejected or unwanted
  double volume = 0.0;                   ///< cell volume [m^3]
};

/// Runs body(i) for i in [0, n) on up to kMaxThreads threads. Each i writes only its own slot, so the result
/// does not depend on the thread count or the schedule.
template <class Body>
void parallelFor(std::size_t n, const Body& body) {
  constexpr std::size_t kBlock = 64;
  const std::size_t n_threads = std::min<std::size_t>(
      {std::max(1u, std::thread::hardware_concurrency()), kMaxThreads, (n + kBlock - 1) / kBlock});
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t begin = next.fetch_add(kBlock); begin < n; begin = next.fetch_add(kBlock)) {
      for (std::size_t i = begin; i < std::min(n, begin + kBlock); ++i) body(i);
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t t = 1; t < n_threads; ++t) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
}

}  // namespace

int autoPolygonSides(double radius, double d) {
  int n = kMinPolygonSides;
  // 1 - cos(x) = 2 sin^2(x / 2), without the cancellation.
  while (2.0 * radius * std::pow(std::sin(kPi / (2.0 * n)), 2) > kMaxSagittaRel * d) ++n;
  return n;
}

VoronoiColumn generateVoronoiColumn(const VoronoiColumnDef& def) {
  RUNOUT_ASSERT(def.d > 0.0 && def.radius > 0.0 && def.height > 0.0);
  RUNOUT_ASSERT(def.kept_fraction >= 0.0 && def.kept_fraction <= 1.0);
  RUNOUT_ASSERT(def.regularity >= 0.0 && def.regularity <= 1.0);
  RUNOUT_ASSERT(def.sphero_radius >= 0.0);
  RUNOUT_ASSERT(def.polygon_sides == 0 || def.polygon_sides >= 3);
  const double d = def.d;
  const double radius = def.radius;
  const double height = def.height;

  VoronoiColumn out;
  out.polygon_sides = def.polygon_sides > 0 ? def.polygon_sides : autoPolygonSides(radius, d);
  const int n_sides = out.polygon_sides;
  out.prism_volume = 0.5 * n_sides * radius * radius * std::sin(2.0 * kPi / n_sides) * height;
  std::vector<Plane> sides;
  for (int k = 0; k < n_sides; ++k) {
    const double phi = (2.0 * k + 1.0) * kPi / n_sides;
    sides.push_back({Vec3(std::cos(phi), std::sin(phi), 0.0), radius * std::cos(kPi / n_sides)});
  }

  // Lattice: nxy x nxy x nz cells of side d, centred on the axis in x and y, from the floor up in z.
  const int nxy = std::max(1, static_cast<int>(std::ceil(2.0 * radius / d - 1e-9)));
  const int nz = std::max(1, static_cast<int>(std::ceil(height / d - 1e-9)));
  const double x0 = -0.5 * nxy * d;
  const Vec3 box_lo(x0, x0, 0.0);
  const Vec3 box_hi(-x0, -x0, height);

  std::mt19937_64 rng(def.seed);
  const double q = def.regularity;
  std::vector<Vec3> seeds;
  seeds.reserve(static_cast<std::size_t>(nxy) * nxy * nz);
  for (int iz = 0; iz < nz; ++iz) {
    for (int iy = 0; iy < nxy; ++iy) {
      for (int ix = 0; ix < nxy; ++ix) {
        const Vec3 corner(x0 + ix * d, x0 + iy * d, iz * d);
        Vec3 s;
        for (int k = 0; k < 3; ++k) s[k] = corner[k] + d * (0.5 * q + (1.0 - q) * uniform01(rng));
        seeds.push_back(s);
      }
    }
  }
  out.n_seeds = static_cast<int>(seeds.size());

  std::vector<int> pool;  // seeds inside the column, ascending
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const Vec3& s = seeds[i];
    if (s.x() * s.x() + s.y() * s.y() <= radius * radius && s.z() <= height)
      pool.push_back(static_cast<int>(i));
  }
  out.n_seeds_inside = static_cast<int>(pool.size());

  // Deletion: Fisher-Yates with our own index draw (std::shuffle's algorithm is unspecified by the standard).
  // It depends on the seeds only, so it is decided before the (parallel) geometry.
  const int n_delete = static_cast<int>(std::lround((1.0 - def.kept_fraction) * out.n_seeds_inside));
  std::vector<int> order = pool;
  for (std::size_t k = order.size(); k > 1; --k) {
    const std::size_t j = std::min(k - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(k)));
    std::swap(order[k - 1], order[j]);
  }
  std::vector<char> wanted(seeds.size(), 0);  // becomes a grain unless rejected
  for (int i : pool) wanted[i] = 1;
  for (int k = 0; k < n_delete; ++k) wanted[order[k]] = 0;
  out.n_deleted = n_delete;

  const DelaunayInfo dt = delaunayInfo(seeds);
  const double min_width = def.min_width_rel * d;
  std::vector<SeedResult> results(seeds.size());
  parallelFor(seeds.size(), [&](std::size_t i) {
    SeedResult& r = results[i];
    r.cell = clippedCell(static_cast<int>(i), seeds, dt, box_lo, box_hi, sides, d);
    if (r.cell) r.volume = massProperties(*r.cell).volume;
    if (!wanted[i] || !r.cell || !isConvexValid(*r.cell, kValidTolRel)) return;
    r.core = erode(*r.cell, def.sphero_radius);
    // The width rule is on the rounded grain, not on the core: a thin core is harmless for contact detection,
    // a thin grain is a sliver (and its small mass sets the time step). On the grain it also does not
    // tighten as r_s grows.
    if (r.core &&
        (!isConvexValid(*r.core, kValidTolRel) || minWidth(*r.core) + 2.0 * def.sphero_radius < min_width)) {
      r.core.reset();
    }
  });

  for (std::size_t i = 0; i < seeds.size(); ++i) {
    SeedResult& r = results[i];
    out.all_cells_volume += r.volume;
    if (!wanted[i]) continue;
    if (!r.core) {
      ++out.n_rejected_degenerate;
      continue;
    }
    out.kept_cells_volume += r.volume;
    out.grains.push_back({std::move(*r.cell), std::move(*r.core)});
  }
  return out;
}

}  // namespace runout::engine
