#include "shared/h5io/surface.h"

#include <array>
#include <cmath>

namespace runout::h5io {

namespace {

using V3 = std::array<double, 3>;

double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const V3& a) { return std::sqrt(dot(a, a)); }

V3 vertex(const GrainTable& g, std::int64_t k) {
  return {g.vertices_m[3 * k], g.vertices_m[3 * k + 1], g.vertices_m[3 * k + 2]};
}

/// Outward unit normal of a planar ring (Newell's method, robust for any convex ring).
V3 ringNormal(const GrainTable& g, std::int64_t f) {
  V3 n{0.0, 0.0, 0.0};
  const std::int64_t b = g.face_vertex_offset[f], e = g.face_vertex_offset[f + 1];
  for (std::int64_t k = b; k < e; ++k) {
    const V3 p = vertex(g, g.face_vertices[k]);
    const V3 q = vertex(g, g.face_vertices[k + 1 < e ? k + 1 : b]);
    n[0] += (p[1] - q[1]) * (p[2] + q[2]);
    n[1] += (p[2] - q[2]) * (p[0] + q[0]);
    n[2] += (p[0] - q[0]) * (p[1] + q[1]);
  }
  const double len = norm(n);
  if (len > 0.0) n = {n[0] / len, n[1] / len, n[2] / len};
  return n;
}

/// Solve the 3x3 system A w = b (Cramer); false when A is near singular relative to its scale.
bool solve3(const std::array<V3, 3>& A, const V3& b, V3& w) {
  auto det3 = [](const V3& c0, const V3& c1, const V3& c2) {
    return c0[0] * (c1[1] * c2[2] - c1[2] * c2[1]) - c1[0] * (c0[1] * c2[2] - c0[2] * c2[1]) +
           c2[0] * (c0[1] * c1[2] - c0[2] * c1[1]);
  };
  // Columns of A.
  const V3 c0{A[0][0], A[1][0], A[2][0]}, c1{A[0][1], A[1][1], A[2][1]}, c2{A[0][2], A[1][2], A[2][2]};
  const double det = det3(c0, c1, c2);
  const double scale = A[0][0] + A[1][1] + A[2][2];  // trace: the number of faces for unit normals
  if (!(std::abs(det) > 1e-6 * scale * scale * scale)) return false;
  w = {det3(b, c1, c2) / det, det3(c0, b, c2) / det, det3(c0, c1, b) / det};
  return true;
}

}  // namespace

SurfaceTopology surfaceTopology(const GrainTable& g) {
  SurfaceTopology t;
  if (g.shape != GrainShape::kSpheroPolyhedron || g.vertex_offset.size() != g.size() + 1 ||
      g.face_offset.size() != g.size() + 1) {
    return t;
  }
  const std::size_t nv = g.vertices_m.size() / 3;
  std::vector<V3> normal_sum(nv, V3{0, 0, 0});
  std::vector<std::array<V3, 3>> ntn(nv, std::array<V3, 3>{});  // sum n n^T per vertex
  t.point_grain.resize(nv, -1);
  for (std::size_t k = 0; k < g.size(); ++k) {
    for (std::int64_t v = g.vertex_offset[k]; v < g.vertex_offset[k + 1]; ++v)
      t.point_grain[v] = static_cast<std::int64_t>(k);
    for (std::int64_t f = g.face_offset[k]; f < g.face_offset[k + 1]; ++f) {
      const V3 n = ringNormal(g, f);
      const std::int64_t b = g.face_vertex_offset[f], e = g.face_vertex_offset[f + 1];
      for (std::int64_t r = b; r < e; ++r) {
        const std::int64_t v = g.face_vertices[r];
        for (int a = 0; a < 3; ++a) {
          normal_sum[v][a] += n[a];
          for (int c = 0; c < 3; ++c) ntn[v][a][c] += n[a] * n[c];
        }
      }
      for (std::int64_t r = b + 1; r + 1 < e; ++r) {  // fan from the ring's first vertex
        t.triangles.insert(t.triangles.end(),
                           {g.face_vertices[b], g.face_vertices[r], g.face_vertices[r + 1]});
        t.triangle_grain.push_back(static_cast<std::int64_t>(k));
      }
    }
  }
  t.points_body_m.resize(3 * nv);
  for (std::size_t k = 0; k < g.size(); ++k) {
    const double rs = g.radius_m[k];
    for (std::int64_t v = g.vertex_offset[k]; v < g.vertex_offset[k + 1]; ++v) {
      // Least squares for n_f . w = r_s: (sum n n^T) w = r_s sum n.
      const V3 rhs{rs * normal_sum[v][0], rs * normal_sum[v][1], rs * normal_sum[v][2]};
      V3 w{0, 0, 0};
      if (!solve3(ntn[v], rhs, w) || norm(w) > 4.0 * rs) {
        const double len = norm(normal_sum[v]);
        w = len > 0.0
                ? V3{rs * normal_sum[v][0] / len, rs * normal_sum[v][1] / len, rs * normal_sum[v][2] / len}
                : V3{0, 0, 0};
      }
      const V3 p = vertex(g, v);
      for (int a = 0; a < 3; ++a) t.points_body_m[3 * v + a] = p[a] + w[a];
    }
  }
  return t;
}

std::vector<double> surfacePoints(const SurfaceTopology& t, const Snapshot& s) {
  const std::size_t nv = t.point_grain.size();
  std::vector<double> out(3 * nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const std::int64_t k = t.point_grain[v];
    const double w = s.q[4 * k], x = s.q[4 * k + 1], y = s.q[4 * k + 2], z = s.q[4 * k + 3];
    // Rotation matrix of the unit quaternion (w, x, y, z).
    const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                            {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                            {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
    const double* p = &t.points_body_m[3 * v];
    for (int a = 0; a < 3; ++a) {
      out[3 * v + a] = s.x_m[3 * k + a] + R[a][0] * p[0] + R[a][1] * p[1] + R[a][2] * p[2];
    }
  }
  return out;
}

}  // namespace runout::h5io
