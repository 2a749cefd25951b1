#include "engine/shape/polyhedron_ops.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "engine/base/assert.h"

namespace runout::engine {
namespace {

struct Bounds {
  Vec3 lo;
  Vec3 hi;
};

Bounds boundsOf(const ConvexPolyhedron& poly) {
  Bounds b{Vec3::Constant(std::numeric_limits<double>::infinity()),
           Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (const Vec3& v : poly.vertices) {
    b.lo = b.lo.cwiseMin(v);
    b.hi = b.hi.cwiseMax(v);
  }
  return b;
}

double diagonalOf(const ConvexPolyhedron& poly) {
  if (poly.vertices.empty()) return 0.0;
  const Bounds b = boundsOf(poly);
  return (b.hi - b.lo).norm();
}

// Twice the vector area of a face (Newell). Taken about the first vertex so that the result does not lose
// digits to the face's distance from the origin.
Vec3 newellVector(const ConvexPolyhedron& poly, const std::vector<int>& face) {
  Vec3 sum = Vec3::Zero();
  const Vec3& o = poly.vertices[face[0]];
  for (std::size_t i = 1; i + 1 < face.size(); ++i) {
    sum += (poly.vertices[face[i]] - o).cross(poly.vertices[face[i + 1]] - o);
  }
  return sum;
}

Vec3 faceMean(const ConvexPolyhedron& poly, const std::vector<int>& face) {
  Vec3 sum = Vec3::Zero();
  for (int i : face) sum += poly.vertices[i];
  return sum / static_cast<double>(face.size());
}

double perimeterOf(const ConvexPolyhedron& poly, const std::vector<int>& face) {
  double p = 0.0;
  for (std::size_t i = 0; i < face.size(); ++i) {
    p += (poly.vertices[face[(i + 1) % face.size()]] - poly.vertices[face[i]]).norm();
  }
  return p;
}

std::uint64_t edgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Orders points lying in a plane of normal n counter-clockwise about n. Only used when the cap loop cannot be
// chained from the faces' cut edges (never observed; kept so that a numerical surprise still gives a cap).
std::vector<int> angularOrder(const std::vector<Vec3>& vertices, std::vector<int> ids, const Vec3& n) {
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  Vec3 centre = Vec3::Zero();
  for (int i : ids) centre += vertices[i];
  centre /= static_cast<double>(ids.size());
  const Vec3 u = n.unitOrthogonal();
  const Vec3 w = n.cross(u);
  std::vector<std::pair<double, int>> keyed;
  keyed.reserve(ids.size());
  for (int i : ids) {
    const Vec3 r = vertices[i] - centre;
    keyed.emplace_back(std::atan2(w.dot(r), u.dot(r)), i);
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> out;
  for (const auto& [angle, i] : keyed) out.push_back(i);
  return out;
}

// Work arrays of clipInto, reused across calls: clipping runs millions of times per column and would
// otherwise spend most of its time in malloc.
struct ClipScratch {
  std::vector<double> s;                            // signed distance per input vertex [m]
  std::vector<int> new_index;                       // input vertex -> output vertex
  std::vector<char> on_cap;                         // per output vertex: lies on the plane
  std::vector<std::pair<std::uint64_t, int>> cuts;  // cut edge key -> output vertex
  std::vector<std::pair<int, int>> cut_edges;       // output-face edges x -> y with both ends on the plane
  std::vector<std::pair<int, int>> rim;             // cut_edges without interior twins
  std::vector<int> next;                            // cap successor per output vertex
  std::vector<int> alias;                           // weld target per output vertex
  std::vector<int> compact;
  std::vector<Vec3> vertices;  // compacted vertices, swapped into the output
};

ClipScratch& clipScratch() {
  thread_local ClipScratch scratch;
  return scratch;
}

// Chains the cap polygon from the rim edges x -> y of the kept faces (the cap runs y -> x). Empty when they
// do not form one simple loop.
std::vector<int> chainCap(const std::vector<std::pair<int, int>>& rim, std::vector<int>& next) {
  std::fill(next.begin(), next.end(), -1);
  for (const auto& [x, y] : rim) {
    if (next[y] != -1) return {};
    next[y] = x;
  }
  std::vector<int> loop;
  loop.reserve(rim.size());
  const int start = rim.front().second;
  int at = start;
  do {
    loop.push_back(at);
    at = next[at];
    if (at < 0 || loop.size() > rim.size()) return {};
  } while (at != start);
  return loop.size() == rim.size() ? loop : std::vector<int>{};
}

int rootOf(const std::vector<int>& alias, int i) {
  while (alias[i] != i) i = alias[i];
  return i;
}

enum class ClipOutcome { kUnchanged, kClipped, kEmpty };

// Clips `in` by `plane` into `out` (which must not alias `in`) with an absolute tolerance tol [m]: erode,
// dilateSharp and clipByPlanes keep the tolerance of their input while the intermediate polyhedra shrink.
// `out` is overwritten, reusing its storage; on kUnchanged and kEmpty its content is unspecified.
ClipOutcome clipInto(const ConvexPolyhedron& in, const Plane& plane, double tol, ConvexPolyhedron& out) {
  ClipScratch& w = clipScratch();
  const std::size_t nv = in.vertices.size();
  w.s.resize(nv);
  double s_max = -std::numeric_limits<double>::infinity();
  double s_min = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < nv; ++i) {
    double si = plane.n.dot(in.vertices[i]) - plane.c;
    if (std::abs(si) <= tol) si = 0.0;
    w.s[i] = si;
    s_max = std::max(s_max, si);
    s_min = std::min(s_min, si);
  }
  if (s_max <= 0.0) return ClipOutcome::kUnchanged;
  if (s_min >= 0.0) return ClipOutcome::kEmpty;
  const std::vector<double>& s = w.s;

  out.vertices.clear();
  w.new_index.assign(nv, -1);
  w.on_cap.clear();
  w.cuts.clear();
  w.cut_edges.clear();
  auto keep = [&](int i) {
    if (w.new_index[i] < 0) {
      w.new_index[i] = static_cast<int>(out.vertices.size());
      out.vertices.push_back(in.vertices[i]);
      w.on_cap.push_back(s[i] == 0.0);
    }
    return w.new_index[i];
  };
  auto cut = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = edgeKey(a, b);
    for (const auto& [k, id] : w.cuts) {
      if (k == key) return id;
    }
    const double t = s[a] / (s[a] - s[b]);
    const int id = static_cast<int>(out.vertices.size());
    out.vertices.push_back(in.vertices[a] + t * (in.vertices[b] - in.vertices[a]));
    w.on_cap.push_back(1);
    w.cuts.emplace_back(key, id);
    return id;
  };
  std::size_t n_faces = 0;
  auto nextFace = [&]() -> std::vector<int>& {
    if (n_faces == out.faces.size()) out.faces.emplace_back();
    std::vector<int>& f = out.faces[n_faces++];
    f.clear();
    return f;
  };

  for (const auto& face : in.faces) {
    // A face with no vertex strictly inside is outside or touches the plane in an edge or a vertex.
    if (std::none_of(face.begin(), face.end(), [&](int i) { return s[i] < 0.0; })) continue;
    std::vector<int>& loop = nextFace();
    int a = face.back();
    for (int b : face) {
      // Edge a -> b, a's turn to be emitted comes after the previous edge's cut.
      if ((s[a] < 0.0 && s[b] > 0.0) || (s[a] > 0.0 && s[b] < 0.0)) loop.push_back(cut(a, b));
      if (s[b] <= 0.0) loop.push_back(keep(b));
      a = b;
    }
    int x = loop.back();
    for (int y : loop) {
      if (w.on_cap[x] && w.on_cap[y]) w.cut_edges.emplace_back(x, y);
      x = y;
    }
  }
  // An on-plane edge listed by two kept faces (both nearly coplanar with the plane) is interior, not cap rim.
  w.rim.clear();
  for (const auto& e : w.cut_edges) {
    const bool twin = std::any_of(w.cut_edges.begin(), w.cut_edges.end(),
                                  [&](const auto& f) { return f.first == e.second && f.second == e.first; });
    if (!twin) w.rim.push_back(e);
  }

  const std::size_t n_out = out.vertices.size();
  bool welded = false;
  if (w.rim.size() >= 3) {
    w.next.resize(n_out);
    std::vector<int> cap = chainCap(w.rim, w.next);
    if (cap.empty()) {
      std::vector<int> ids;
      for (const auto& [x, y] : w.rim) ids.push_back(x);
      cap = angularOrder(out.vertices, ids, plane.n);
    }
    // Weld consecutive rim vertices closer than tol (a corner cut off within the tolerance).
    w.alias.resize(n_out);
    for (std::size_t i = 0; i < n_out; ++i) w.alias[i] = static_cast<int>(i);
    std::vector<int>& ring = nextFace();
    for (int id : cap) {
      if (!ring.empty() && (out.vertices[id] - out.vertices[ring.back()]).norm() <= tol) {
        w.alias[id] = ring.back();
        welded = true;
      } else {
        ring.push_back(id);
      }
    }
    while (ring.size() > 1 && (out.vertices[ring.back()] - out.vertices[ring.front()]).norm() <= tol) {
      w.alias[ring.back()] = ring.front();
      ring.pop_back();
      welded = true;
    }
  }

  // After a weld: remap, drop repeated neighbours and collapsed or zero-area faces. Without one no face can
  // degenerate: each kept face keeps a vertex more than tol inside and a chord longer than tol on the plane.
  std::size_t kept = 0;
  bool dropped = false;
  for (std::size_t f = 0; f < n_faces; ++f) {
    std::vector<int>& face = out.faces[f];
    if (welded) {
      bool touched = false;
      std::size_t m = 0;
      for (int id : face) {
        const int r = rootOf(w.alias, id);
        touched = touched || w.on_cap[r];
        if (m == 0 || face[m - 1] != r) face[m++] = r;
      }
      while (m > 1 && face[m - 1] == face[0]) --m;
      face.resize(m);
      if (m < 3 || (touched && newellVector(out, face).norm() <= tol * perimeterOf(out, face))) {
        dropped = true;
        continue;
      }
    } else if (face.size() < 3) {
      dropped = true;
      continue;
    }
    if (kept != f) std::swap(out.faces[kept], face);
    ++kept;
  }
  out.faces.resize(kept);
  if (out.faces.size() < 4) return ClipOutcome::kEmpty;
  if (!welded && !dropped) return ClipOutcome::kClipped;

  // Compact: keep only the vertices some face still uses.
  w.compact.assign(n_out, -1);
  std::vector<Vec3>& vertices = w.vertices;
  vertices.clear();
  for (auto& face : out.faces) {
    for (int& id : face) {
      if (w.compact[id] < 0) {
        w.compact[id] = static_cast<int>(vertices.size());
        vertices.push_back(out.vertices[id]);
      }
      id = w.compact[id];
    }
  }
  out.vertices.swap(vertices);
  return out.vertices.size() < 4 ? ClipOutcome::kEmpty : ClipOutcome::kClipped;
}

// Successive clipping by `planes` with one absolute tolerance, ping-ponging between two buffers.
std::optional<ConvexPolyhedron> clipAll(const ConvexPolyhedron& poly, const std::vector<Plane>& planes,
                                        double tol) {
  ConvexPolyhedron current = poly;
  ConvexPolyhedron spare;
  for (const Plane& plane : planes) {
    switch (clipInto(current, plane, tol, spare)) {
      case ClipOutcome::kUnchanged:
        break;
      case ClipOutcome::kClipped:
        std::swap(current, spare);
        break;
      case ClipOutcome::kEmpty:
        return std::nullopt;
    }
  }
  return current;
}

}  // namespace

ConvexPolyhedron makeBox(const Vec3& lo, const Vec3& hi) {
  RUNOUT_ASSERT((hi - lo).minCoeff() > 0.0);
  ConvexPolyhedron box;
  // Vertex i has x = hi if bit 0 is set, y = hi if bit 1, z = hi if bit 2.
  for (int i = 0; i < 8; ++i) {
    box.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                              (i & 4) ? hi.z() : lo.z());
  }
  box.faces = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  return box;
}

std::optional<ConvexPolyhedron> clipByPlane(const ConvexPolyhedron& poly, const Plane& plane) {
  ConvexPolyhedron out;
  switch (clipInto(poly, plane, kClipTolRel * diagonalOf(poly), out)) {
    case ClipOutcome::kUnchanged:
      return poly;
    case ClipOutcome::kClipped:
      return out;
    case ClipOutcome::kEmpty:
      break;
  }
  return std::nullopt;
}

std::optional<ConvexPolyhedron> clipByPlanes(const ConvexPolyhedron& poly, const std::vector<Plane>& planes) {
  return clipAll(poly, planes, kClipTolRel * diagonalOf(poly));
}

std::vector<Plane> facePlanes(const ConvexPolyhedron& poly) {
  std::vector<Plane> planes;
  planes.reserve(poly.faces.size());
  for (const auto& face : poly.faces) {
    const Vec3 n = newellVector(poly, face).normalized();
    planes.push_back({n, n.dot(faceMean(poly, face))});
  }
  return planes;
}

MassProps massProperties(const ConvexPolyhedron& poly) {
  MassProps props;
  if (poly.vertices.empty()) return props;
  Vec3 origin = Vec3::Zero();
  for (const Vec3& v : poly.vertices) origin += v;
  origin /= static_cast<double>(poly.vertices.size());

  // Tetrahedron (0, a, b, c) with det = a.(b x c) = 6 V: first moment det/24 (a+b+c); second moment
  // det/120 (aa' + bb' + cc' + (a+b+c)(a+b+c)') (the canonical-tetrahedron integrals, e.g. Tonon 2004).
  double det_sum = 0.0;
  Vec3 first = Vec3::Zero();
  Mat3 second = Mat3::Zero();
  for (const auto& face : poly.faces) {
    const Vec3 a = poly.vertices[face[0]] - origin;
    for (std::size_t k = 1; k + 1 < face.size(); ++k) {
      const Vec3 b = poly.vertices[face[k]] - origin;
      const Vec3 c = poly.vertices[face[k + 1]] - origin;
      const double det = a.dot(b.cross(c));
      const Vec3 sum = a + b + c;
      det_sum += det;
      first += det * sum;
      second += det * (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
    }
  }
  props.volume = det_sum / 6.0;
  if (props.volume <= 0.0) return props;
  const Vec3 g = first / (24.0 * props.volume);
  const Mat3 cov = second / 120.0 - props.volume * g * g.transpose();
  props.centroid = origin + g;
  props.inertia = cov.trace() * Mat3::Identity() - cov;
  return props;
}

std::optional<ConvexPolyhedron> erode(const ConvexPolyhedron& poly, double r) {
  RUNOUT_ASSERT(r >= 0.0);
  std::vector<Plane> planes = facePlanes(poly);
  for (Plane& p : planes) p.c -= r;
  return clipAll(poly, planes, kClipTolRel * diagonalOf(poly));
}

std::optional<ConvexPolyhedron> dilateSharp(const ConvexPolyhedron& poly, double r) {
  RUNOUT_ASSERT(r >= 0.0);
  if (poly.vertices.empty()) return std::nullopt;
  std::vector<Plane> planes = facePlanes(poly);
  for (Plane& p : planes) p.c += r;
  const Bounds b = boundsOf(poly);
  const double diag = (b.hi - b.lo).norm();
  const double tol = kClipTolRel * (diag + 2.0 * r);
  // Start from a box that holds the result, checked after the fact: a vertex on the box means the margin was
  // too small (a sharp vertex moves out by r / sin of its half-angle), so grow it and try again.
  double margin = 4.0 * (diag + r);
  for (int attempt = 0; attempt < 4; ++attempt, margin *= 100.0) {
    const Vec3 lo = b.lo - Vec3::Constant(margin);
    const Vec3 hi = b.hi + Vec3::Constant(margin);
    std::optional<ConvexPolyhedron> out = clipAll(makeBox(lo, hi), planes, tol);
    if (!out) return std::nullopt;
    const Bounds ob = boundsOf(*out);
    const double box_tol = 1e-6 * margin;
    if ((ob.lo - lo).minCoeff() > box_tol && (hi - ob.hi).minCoeff() > box_tol) return out;
  }
  return std::nullopt;
}

double minWidth(const ConvexPolyhedron& poly) {
  double width = std::numeric_limits<double>::infinity();
  for (const Plane& p : facePlanes(poly)) {
    double lowest = std::numeric_limits<double>::infinity();
    for (const Vec3& v : poly.vertices) lowest = std::min(lowest, p.n.dot(v));
    width = std::min(width, p.c - lowest);
  }
  return poly.faces.empty() ? 0.0 : width;
}

double spheroVolume(const ConvexPolyhedron& core, double r) {
  const double volume = massProperties(core).volume;
  double area = 0.0;
  std::vector<Vec3> normals;
  normals.reserve(core.faces.size());
  // (edge key, face) per directed edge; after sorting, the two faces of an edge are adjacent.
  std::vector<std::pair<std::uint64_t, int>> edge_faces;
  for (std::size_t f = 0; f < core.faces.size(); ++f) {
    const auto& face = core.faces[f];
    const Vec3 nv = newellVector(core, face);
    area += 0.5 * nv.norm();
    normals.push_back(nv.normalized());
    for (std::size_t k = 0; k < face.size(); ++k) {
      edge_faces.emplace_back(edgeKey(face[k], face[(k + 1) % face.size()]), static_cast<int>(f));
    }
  }
  std::sort(edge_faces.begin(), edge_faces.end());
  double edge_term = 0.0;  // sum of L_e times the exterior angle pi - dihedral_e
  for (std::size_t k = 0; k + 1 < edge_faces.size(); ++k) {
    if (edge_faces[k].first != edge_faces[k + 1].first) continue;
    const std::uint64_t key = edge_faces[k].first;
    const Vec3& a = core.vertices[static_cast<std::size_t>(key >> 32)];
    const Vec3& b = core.vertices[static_cast<std::size_t>(key & 0xffffffffu)];
    const Vec3& n1 = normals[edge_faces[k].second];
    const Vec3& n2 = normals[edge_faces[k + 1].second];
    edge_term += (b - a).norm() * std::atan2(n1.cross(n2).norm(), n1.dot(n2));
    ++k;
  }
  return volume + area * r + 0.5 * edge_term * r * r + 4.0 / 3.0 * kPi * r * r * r;
}

bool isConvexValid(const ConvexPolyhedron& poly, double tol_rel) {
  const std::size_t nv = poly.vertices.size();
  if (nv < 4 || poly.faces.size() < 4) return false;
  for (const Vec3& v : poly.vertices) {
    if (!v.allFinite()) return false;
  }
  const double diag = diagonalOf(poly);
  if (!(diag > 0.0)) return false;
  const double tol = tol_rel * diag;

  std::vector<char> used(nv, 0);
  std::vector<std::uint64_t> directed;  // a << 32 | b for each face edge a -> b
  for (const auto& face : poly.faces) {
    if (face.size() < 3) return false;
    for (std::size_t k = 0; k < face.size(); ++k) {
      const int a = face[k];
      const int b = face[(k + 1) % face.size()];
      if (a < 0 || static_cast<std::size_t>(a) >= nv) return false;
      if (std::count(face.begin(), face.end(), a) != 1) return false;
      used[a] = 1;
      directed.push_back((static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b));
    }
    // Only a face without any direction is refused here; a tiny face (near-degenerate Voronoi vertices give
    // 1e-8 d ones) is judged by the plane tests below like any other.
    if (!(newellVector(poly, face).norm() > 0.0)) return false;
  }
  if (std::find(used.begin(), used.end(), 0) != used.end()) return false;

  // Closed, consistently oriented 2-manifold: every directed edge once, and its reverse once.
  std::sort(directed.begin(), directed.end());
  if (std::adjacent_find(directed.begin(), directed.end()) != directed.end()) return false;
  for (std::uint64_t e : directed) {
    const std::uint64_t reverse = (e << 32) | (e >> 32);
    if (!std::binary_search(directed.begin(), directed.end(), reverse)) return false;
  }
  const long euler =
      static_cast<long>(nv) - static_cast<long>(directed.size() / 2) + static_cast<long>(poly.faces.size());
  if (euler != 2) return false;

  const std::vector<Plane> planes = facePlanes(poly);
  for (std::size_t f = 0; f < planes.size(); ++f) {
    for (int i : poly.faces[f]) {
      if (std::abs(planes[f].n.dot(poly.vertices[i]) - planes[f].c) > tol) return false;
    }
    for (const Vec3& v : poly.vertices) {
      if (planes[f].n.dot(v) - planes[f].c > tol) return false;
    }
  }
  return massProperties(poly).volume > 0.0;
}

BodyFrameGrain toBodyFrame(const ConvexPolyhedron& mass_shape, const ConvexPolyhedron& core_world) {
  const MassProps props = massProperties(mass_shape);
  const Eigen::SelfAdjointEigenSolver<Mat3> solver(props.inertia);
  Mat3 axes = solver.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);

  BodyFrameGrain grain;
  grain.position = props.centroid;
  grain.orientation = Quat(axes).normalized();
  grain.volume = props.volume;
  grain.principal_inertia = solver.eigenvalues();
  // Body vertices from the stored quaternion's own matrix, so that world = position + orientation * body
  // holds to rounding for the rotation the engine will actually apply.
  const Mat3 to_body = grain.orientation.toRotationMatrix().transpose();
  grain.core_body.faces = core_world.faces;
  grain.core_body.vertices.reserve(core_world.vertices.size());
  for (const Vec3& v : core_world.vertices)
    grain.core_body.vertices.push_back(to_body * (v - props.centroid));
  return grain;
}

}  // namespace runout::engine
