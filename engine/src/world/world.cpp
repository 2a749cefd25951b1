#include "engine/world/world.h"

namespace runout::engine {

KineticEnergy kineticEnergy(const World& w) {
  KineticEnergy e;
  for (int i = 0; i < w.size(); ++i) {
    e.translational += 0.5 * w.mass[i] * w.v[i].squaredNorm();
    e.rotational += 0.5 * w.omega[i].dot(w.L[i]);
  }
  return e;
}

double potentialEnergy(const World& w) {
  double e = 0.0;
  for (int i = 0; i < w.size(); ++i) e += w.mass[i] * kGravity * w.x[i].z();
  return e;
}

void updateGrainAngularVelocity(World& w, int i) {
  if (w.shape == GrainShape::kSphere) {
    w.omega[i] = w.L[i] / w.inertia[i].x();
    return;
  }
  const Mat3& r = w.rot[i];
  const Vec3 pi_body = r.transpose() * w.L[i];
  w.omega[i] = r * pi_body.cwiseQuotient(w.inertia[i]);
}

void updateAngularVelocity(World& w) {
  const int n = w.size();
  if (w.shape == GrainShape::kSpheroPolyhedron && static_cast<int>(w.rot.size()) != n) updateWorldGeometry(w);
  for (int i = 0; i < n; ++i) updateGrainAngularVelocity(w, i);
}

void updateGrainGeometry(World& w, int i) {
  const ShapeTable& s = w.shapes;
  const Mat3 r = w.q[i].toRotationMatrix();
  w.rot[i] = r;
  const Vec3 c = w.x[i];
  for (int k = s.vert_begin[i]; k < s.vert_begin[i + 1]; ++k) w.vert_world[k] = c + r * s.vert_body[k];
  if (!w.keep_normal_world) return;
  for (int f = s.face_begin[i]; f < s.face_begin[i + 1]; ++f) w.normal_world[f] = r * s.face_normal_body[f];
}

void updateWorldGeometry(World& w) {
  if (w.shape != GrainShape::kSpheroPolyhedron) return;
  const ShapeTable& s = w.shapes;
  w.rot.resize(w.size());
  if (static_cast<int>(w.vert_world.size()) != s.vertCount()) w.vert_world.resize(s.vertCount());
  if (w.keep_normal_world && static_cast<int>(w.normal_world.size()) != s.faceCount())
    w.normal_world.resize(s.faceCount());
  for (int i = 0; i < w.size(); ++i) updateGrainGeometry(w, i);
}

}  // namespace runout::engine
