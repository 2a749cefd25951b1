#include "engine/world/world_builder.h"

#include <algorithm>
#include <initializer_list>
#include <set>
#include <utility>

#include "engine/base/assert.h"

namespace runout::engine {
namespace {

void pushCommon(World& w, double mass, const Vec3& inertia, double radius, double bound, double volume,
                const Vec3& x, const Quat& q) {
  w.mass.push_back(mass);
  w.inv_mass.push_back(1.0 / mass);
  w.inertia.push_back(inertia);
  w.radius.push_back(radius);
  w.bound_radius.push_back(bound);
  w.volume.push_back(volume);
  w.x.push_back(x);
  w.v.push_back(Vec3::Zero());
  w.q.push_back(q);
  w.L.push_back(Vec3::Zero());
  w.omega.push_back(Vec3::Zero());
  w.force.push_back(Vec3::Zero());
  w.torque.push_back(Vec3::Zero());
}

/// Appends grain i's edges to s.edge: each side of its face rings once, as (low, high) global vertex
/// indices, in increasing order (the order the feature keys and the patch shapes' edges follow).
void appendGrainEdges(ShapeTable& s, int i) {
  std::set<std::pair<int, int>> edges;
  for (int f = s.face_begin[i]; f < s.face_begin[i + 1]; ++f) {
    const int k0 = s.face_vert_begin[f], k1 = s.face_vert_begin[f + 1];
    for (int k = k0; k < k1; ++k) {
      const int a = s.face_vert[k], b = s.face_vert[k + 1 < k1 ? k + 1 : k0];
      edges.emplace(std::min(a, b), std::max(a, b));
    }
  }
  for (const auto& [a, b] : edges) s.edge.push_back({a, b});
}

}  // namespace

void restoreEdges(ShapeTable& s) {
  if (s.edge.size() == s.edge_half_len.size()) return;
  std::vector<std::array<int, 2>>().swap(s.edge);
  s.edge.reserve(s.edge_half_len.size());
  for (int i = 0; i + 1 < static_cast<int>(s.vert_begin.size()); ++i) appendGrainEdges(s, i);
  RUNOUT_ASSERT(s.edge.size() == s.edge_half_len.size());
}

int addPolyGrain(World& w, const ConvexPolyhedron& core, double r_s, double mass, const Vec3& inertia,
                 const Vec3& x, const Quat& q, double volume) {
  RUNOUT_ASSERT(w.shape == GrainShape::kSpheroPolyhedron);
  ShapeTable& s = w.shapes;
  if (s.vert_begin.empty()) {
    s.vert_begin.push_back(0);
    s.edge_begin.push_back(0);
    s.face_begin.push_back(0);
    s.face_vert_begin.push_back(0);
  }
  const int base = s.vertCount();
  double reach = 0.0;
  for (const Vec3& p : core.vertices) {
    s.vert_body.push_back(p);
    reach = std::max(reach, p.norm());
  }
  for (const auto& f : core.faces) {
    Vec3 nrm = Vec3::Zero();  // Newell's normal: robust for slightly non-planar or sliver faces
    for (size_t k = 0; k < f.size(); ++k) {
      const Vec3& a = core.vertices[f[k]];
      const Vec3& b = core.vertices[f[(k + 1) % f.size()]];
      nrm += Vec3((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()),
                  (a.x() - b.x()) * (a.y() + b.y()));
      s.face_vert.push_back(base + f[k]);
    }
    s.face_vert_begin.push_back(static_cast<int>(s.face_vert.size()));
    s.face_normal_body.push_back(nrm.normalized());
  }
  s.vert_begin.push_back(s.vertCount());
  s.face_begin.push_back(s.faceCount());
  const int grain = static_cast<int>(s.vert_begin.size()) - 2;
  appendGrainEdges(s, grain);
  for (std::size_t e = s.edge_half_len.size(); e < s.edge.size(); ++e)
    s.edge_half_len.push_back(
        0.5 * (core.vertices[s.edge[e][0] - base] - core.vertices[s.edge[e][1] - base]).norm());
  s.edge_begin.push_back(static_cast<int>(s.edge.size()));
  pushCommon(w, mass, inertia, r_s, reach + r_s, volume, x, q);
  w.vert_world.resize(s.vertCount());
  w.normal_world.resize(s.faceCount());
  return w.size() - 1;
}

namespace {
/// A copy of exactly v.size() elements replaces v (rejected: shrink_to_fit, which the standard lets an
/// implementation ignore, base/release.h).
template <class T>
void fit(std::vector<T>& v) {
  if (v.capacity() > v.size()) std::vector<T>(v.begin(), v.end()).swap(v);
}
}  // namespace

void fitWorld(World& w) {
  for (auto* v : {&w.mass, &w.inv_mass, &w.radius, &w.bound_radius, &w.volume}) fit(*v);
  for (auto* v :
       {&w.inertia, &w.x, &w.v, &w.L, &w.omega, &w.force, &w.torque, &w.vert_world, &w.normal_world})
    fit(*v);
  fit(w.q);
  fit(w.rot);
  ShapeTable& s = w.shapes;
  for (auto* v : {&s.vert_begin, &s.edge_begin, &s.face_begin, &s.face_vert_begin, &s.face_vert}) fit(*v);
  fit(s.vert_body);
  fit(s.face_normal_body);
  fit(s.edge);
  fit(s.edge_half_len);
}

int addSphereGrain(World& w, double radius, double rho, const Vec3& x) {
  RUNOUT_ASSERT(w.shape == GrainShape::kSphere);
  const double vol = 4.0 / 3.0 * kPi * radius * radius * radius;
  const double m = rho * vol;
  const double i = 0.4 * m * radius * radius;
  pushCommon(w, m, Vec3(i, i, i), radius, radius, vol, x, Quat::Identity());
  return w.size() - 1;
}

ConvexPolyhedron boxCore(const Vec3& h) {
  ConvexPolyhedron p;
  for (int k = 0; k < 8; ++k)
    p.vertices.emplace_back((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(), (k & 4) ? h.z() : -h.z());
  // CCW seen from outside.
  p.faces = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  return p;
}

void boxMass(const Vec3& h, double r, double rho, double& mass, Vec3& inertia, double& volume) {
  const Vec3 e = 2.0 * (h + Vec3::Constant(r));
  volume = e.x() * e.y() * e.z();
  mass = rho * volume;
  inertia = Vec3(mass / 12.0 * (e.y() * e.y() + e.z() * e.z()), mass / 12.0 * (e.x() * e.x() + e.z() * e.z()),
                 mass / 12.0 * (e.x() * e.x() + e.y() * e.y()));
}

int addBoxGrain(World& world, const Vec3& h, double sphero_radius_m, double density_kg_m3, const Vec3& x,
                const Quat& q) {
  double m = 0.0, vol = 0.0;
  Vec3 inertia;
  boxMass(h, sphero_radius_m, density_kg_m3, m, inertia, vol);
  return addPolyGrain(world, boxCore(h), sphero_radius_m, m, inertia, x, q, vol);
}

}  // namespace runout::engine
