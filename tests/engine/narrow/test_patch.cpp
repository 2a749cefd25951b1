// Contact geometry of the patch law (engine/src/narrow/patch.h, docs/patch-contacts.md): face-face patches
// of cubes against closed forms, the restoring moment of a tilted face, the feature fallback, symmetry under
// swapping the grains and invariance under a rigid motion, neighbouring cells of a real Voronoi tessellation,
// and the soundness of every cull level against a brute-force count (a culled pair must never touch).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "engine/shape/polyhedron_ops.h"
#include "engine/shape/voronoi_column.h"
#include "narrow/distance.h"
#include "narrow/patch.h"

// Allocations of this executable so far (alloc_counter.cpp replaces the global operator new; apart, so its
// malloc/free pairing is not inlined into this file).
long long allocationCount();

namespace runout::engine {
namespace {

constexpr double kH = 0.5;   // cube half size [m] (unit cubes)
constexpr double kR = 0.05;  // sphero-radius [m]
constexpr double kKn = 1e4;  // a normal stiffness [N/m], for forces and moments from the manifold

PatchShapeData cubeShape(double h = kH) {
  PatchShapeResult r = makePatchShape(makeBox(Vec3::Constant(-h), Vec3::Constant(h)));
  EXPECT_TRUE(r.shape.has_value()) << r.error;
  return *r.shape;
}

double weightSum(const PatchManifold& m) {
  double s = 0.0;
  for (int i = 0; i < m.count; ++i) s += m.points[i].weight;
  return s;
}

// Force and moment about `about` that the manifold's springs exert on B: sum_i k w_i delta_i n_i.
void forceOnB(const PatchManifold& m, const Vec3& about, Vec3& f, Vec3& t) {
  f.setZero();
  t.setZero();
  for (int i = 0; i < m.count; ++i) {
    const ManifoldPoint& p = m.points[i];
    const Vec3 fi = kKn * p.weight * p.overlap * p.normal;
    f += fi;
    t += (p.point - about).cross(fi);
  }
}

// True when every point of `pts` has a counterpart in `ref` within tol (order free), with the same overlap
// and weight.
bool samePoints(const PatchManifold& m, const PatchManifold& ref, double tol) {
  if (m.count != ref.count) return false;
  for (int i = 0; i < m.count; ++i) {
    bool found = false;
    for (int j = 0; j < ref.count && !found; ++j) {
      found = (m.points[i].point - ref.points[j].point).norm() < tol &&
              std::abs(m.points[i].overlap - ref.points[j].overlap) < tol &&
              std::abs(m.points[i].weight - ref.points[j].weight) < 1e-9;
    }
    if (!found) return false;
  }
  return true;
}

TEST(Patch, AlignedCubesFaceToFace) {
  const PatchShapeData cube = cubeShape();
  const double delta = 0.01;
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const PosedGrain b = poseGrain(cube, Vec3(0, 0, 2 * kH + 2 * kR - delta), Quat::Identity(), kR);
  PatchPolygon poly;
  const PatchManifold m = computePatchManifold(a.view(), b.view(), nullptr, &poly);
  ASSERT_EQ(m.kind, ManifoldKind::kFaceFace);
  EXPECT_NEAR(m.area, 1.0, 1e-12);
  EXPECT_NEAR((m.normal - Vec3::UnitZ()).norm(), 0.0, 1e-15);
  // Centroid in the middle of the overlap: A's dilated top at h + r, B's dilated bottom at h + r - delta.
  EXPECT_NEAR((m.centroid - Vec3(0, 0, kH + kR - 0.5 * delta)).norm(), 0.0, 1e-13);
  EXPECT_EQ(poly.count, 4);
  ASSERT_EQ(m.count, 4);
  EXPECT_NEAR(weightSum(m), 1.0, 1e-15);
  for (int i = 0; i < m.count; ++i) {
    EXPECT_NEAR(m.points[i].overlap, delta, 1e-13);
    EXPECT_NEAR(m.points[i].point.z(), kH + kR - 0.5 * delta, 1e-13);
    // The square's four points are sqrt(2 L^2 / 12) = L / sqrt(6) from the centre, inside it.
    EXPECT_NEAR(Eigen::Vector2d(m.points[i].point.x(), m.points[i].point.y()).norm(), 1.0 / std::sqrt(6.0),
                1e-12);
  }
  EXPECT_NEAR(m.mean_overlap, delta, 1e-13);
  // One pair, one stiffness: the pair force is k delta, not k delta times the 56 springs of the feature sum.
  Vec3 f, t;
  forceOnB(m, b.x, f, t);
  EXPECT_NEAR((f - kKn * delta * Vec3::UnitZ()).norm(), 0.0, 1e-9 * kKn * delta);
  EXPECT_LT(t.norm(), 1e-9 * kKn * delta);
}

TEST(Patch, OffsetCubesPartialOverlap) {
  const PatchShapeData cube = cubeShape();
  const double delta = 0.004;
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const PosedGrain b = poseGrain(cube, Vec3(0.3, 0.2, 2 * kH + 2 * kR - delta), Quat::Identity(), kR);
  const PatchManifold m = computePatchManifold(a.view(), b.view());
  ASSERT_EQ(m.kind, ManifoldKind::kFaceFace);
  // Overlap of [-0.5, 0.5]^2 and [-0.2, 0.8] x [-0.3, 0.7]: 0.7 x 0.8 centred at (0.15, 0.1).
  EXPECT_NEAR(m.area, 0.56, 1e-12);
  EXPECT_NEAR((m.centroid - Vec3(0.15, 0.1, kH + kR - 0.5 * delta)).norm(), 0.0, 1e-12);
  ASSERT_EQ(m.count, 4);
  // Principal axes of the rectangle: the long side (0.8, along y) first, at 0.8 / sqrt(6), then 0.7 /
  // sqrt(6).
  const double sy = 0.8 / std::sqrt(6.0), sx = 0.7 / std::sqrt(6.0);
  PatchManifold expect;
  expect.count = 4;
  const double z = kH + kR - 0.5 * delta;
  const Vec3 pts[4] = {{0.15, 0.1 + sy, z}, {0.15, 0.1 - sy, z}, {0.15 + sx, 0.1, z}, {0.15 - sx, 0.1, z}};
  for (int i = 0; i < 4; ++i) expect.points[i] = {pts[i], Vec3::UnitZ(), delta, 0.25};
  EXPECT_TRUE(samePoints(m, expect, 1e-12));
}

// B tilted by theta about the x axis, its bottom face centre at height h + 2 r - delta_c over A's top centre.
PosedGrain tiltedCube(const PatchShape& cube, double theta, double delta_c,
                      const Vec3& shift = Vec3::Zero()) {
  const Quat q(Eigen::AngleAxisd(theta, Vec3::UnitX()));
  const Vec3 bottom_centre(0, 0, kH + 2 * kR - delta_c);
  return poseGrain(cube, bottom_centre + shift - q * Vec3(0, 0, -kH), q, kR);
}

TEST(Patch, TiltedFaceGivesRestoringMoment) {
  const PatchShapeData cube = cubeShape();
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const double delta_c = 0.01;
  for (const double theta : {0.005, -0.005, 0.002}) {
    const PosedGrain b = tiltedCube(cube, theta, delta_c);
    const PatchManifold m = computePatchManifold(a.view(), b.view());
    ASSERT_EQ(m.kind, ManifoldKind::kFaceFace) << theta;
    // The whole face still overlaps (slope theta across L = 1 is below 2 delta_c). Projected along the
    // bisector, which leans by theta / 2, the two squares (core gap 2 r - delta_c apart) shift by
    // (2 r - delta_c) theta / 2 against each other: that is the area lost.
    EXPECT_NEAR(m.area, 1.0 - (2 * kR - delta_c) * std::abs(theta) / 2, 1e-5) << theta;
    EXPECT_NEAR(weightSum(m), 1.0, 1e-15);
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < m.count; ++i)
      lo = std::min(lo, m.points[i].overlap), hi = std::max(hi, m.points[i].overlap);
    EXPECT_GT(hi - lo, 0.5 * std::abs(theta) / std::sqrt(6.0)) << "the points must feel the tilt";
    Vec3 f, t;
    forceOnB(m, b.x, f, t);
    // Tilting by +theta about x lifts B's face at y > 0: the deeper side y < 0 pushes harder, the moment on B
    // is about -x. Closed form of the linear overlap field delta_c - theta y over the unit square, about the
    // patch centre: M_x = -k theta (int y^2 dA) / A = -k theta / 12 (the pair stiffness k spread over the
    // area). About B's centre the tilted resultant adds a small lever-arm term; only the sign is checked
    // there.
    Vec3 fc, tc;
    forceOnB(m, m.centroid, fc, tc);
    EXPECT_LT(tc.x() * theta, 0.0) << "restoring about the patch centre";
    EXPECT_NEAR(tc.x(), -kKn * theta / 12.0, 0.02 * kKn * std::abs(theta) / 12.0) << theta;
    EXPECT_LT(t.x() * theta, 0.0) << "restoring about B's centre";
    EXPECT_NEAR(f.z(), kKn * delta_c, 1e-3 * kKn * delta_c);
  }
}

// The four points are a quadrature exact to degree 2 over the patch: for the affine overlap field they give
// its area mean, its first moment about the centroid and its mean square (the elastic energy of
// docs/patch-contacts.md 3) exactly. Reference integrals over the polygon by a fan of triangles with the
// edge-midpoint rule (exact for quadratics on a triangle).
void expectExactQuadrature(const PatchManifold& m, const PatchPolygon& poly) {
  ASSERT_GE(poly.count, 3);
  double area = 0.0, i1 = 0.0, i2 = 0.0;
  Vec3 moment = Vec3::Zero();
  for (int k = 1; k + 1 < poly.count; ++k) {
    const int t[3] = {0, k, k + 1};
    const double at =
        0.5 * (poly.vert[t[1]] - poly.vert[t[0]]).cross(poly.vert[t[2]] - poly.vert[t[0]]).dot(m.normal);
    area += at;
    for (int e = 0; e < 3; ++e) {
      const int p = t[e], q = t[(e + 1) % 3];
      const double d = 0.5 * (poly.overlap[p] + poly.overlap[q]);
      const Vec3 x = 0.5 * (poly.vert[p] + poly.vert[q]) - m.centroid;
      i1 += at / 3 * d;
      i2 += at / 3 * d * d;
      moment += at / 3 * d * x;
    }
  }
  double q1 = 0.0, q2 = 0.0;
  Vec3 qm = Vec3::Zero();
  for (int i = 0; i < m.count; ++i) {
    const ManifoldPoint& p = m.points[i];
    q1 += p.weight * p.overlap;
    q2 += p.weight * p.overlap * p.overlap;
    qm += p.weight * p.overlap * (p.point - m.centroid);
  }
  const double dmax = *std::max_element(poly.overlap.begin(), poly.overlap.begin() + poly.count);
  EXPECT_NEAR(area, m.area, 1e-12 * m.area);
  EXPECT_NEAR(q1, i1 / area, 1e-9 * dmax);
  EXPECT_NEAR(q2, i2 / area, 1e-9 * dmax * dmax);
  // In-plane part of the first moment (the points sit at the mid height, the polygon too).
  const Vec3 dm = qm - moment / area;
  EXPECT_LT((dm - dm.dot(m.normal) * m.normal).norm(), 1e-9 * dmax * std::sqrt(m.area));
}

TEST(Patch, FourPointsAreExactForTheOverlapField) {
  const PatchShapeData cube = cubeShape();
  const PatchShapeData small = cubeShape(0.3);
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  // A small cube turned about z (an octagonal patch), tilted about a skew axis, half off A's edge.
  const Quat q = Quat(Eigen::AngleAxisd(0.02, Vec3(1, 0.4, 0).normalized())) *
                 Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
  const PosedGrain b = poseGrain(small, Vec3(0.4, -0.15, kH + 0.3 + 2 * kR - 0.006), q, kR);
  PatchPolygon poly;
  const PatchManifold m = computePatchManifold(a.view(), b.view(), nullptr, &poly);
  ASSERT_EQ(m.kind, ManifoldKind::kFaceFace);
  EXPECT_GE(poly.count, 5);
  expectExactQuadrature(m, poly);
  // And the points lie in the polygon.
  for (int i = 0; i < m.count; ++i) {
    for (int e = 0; e < poly.count; ++e) {
      const Vec3& p = poly.vert[e];
      const Vec3& r = poly.vert[(e + 1) % poly.count];
      EXPECT_GE((r - p).cross(m.points[i].point - p).dot(m.normal), -1e-12);
    }
  }
}

TEST(Patch, TiltPastTheOverlapClipsThePatch) {
  const PatchShapeData cube = cubeShape();
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  // Overlap delta_c - theta y reaches zero at y0 = delta_c / theta = 0.25: the patch is y in [-0.5, 0.25].
  const double theta = 0.04, delta_c = 0.01;
  const PosedGrain b = tiltedCube(cube, theta, delta_c);
  PatchPolygon poly;
  const PatchManifold m = computePatchManifold(a.view(), b.view(), nullptr, &poly);
  ASSERT_EQ(m.kind, ManifoldKind::kFaceFace);
  EXPECT_NEAR(m.area, 0.75, 0.01);
  double zero_count = 0;
  for (int k = 0; k < poly.count; ++k) {
    EXPECT_GE(poly.overlap[k], 0.0);
    if (poly.overlap[k] < 1e-12) ++zero_count;
  }
  EXPECT_EQ(zero_count, 2) << "the no-tension edge of the patch";
  for (int i = 0; i < m.count; ++i) EXPECT_GE(m.points[i].overlap, 0.0);
  expectExactQuadrature(m, poly);
  Vec3 f, t;
  forceOnB(m, m.centroid, f, t);
  EXPECT_LT(t.x(), 0.0);
}

// B tilted by theta about x with its lowest edge (body y = z = -h) at core gap 2 r - delta_edge over A's top.
PosedGrain edgeLedCube(const PatchShape& cube, double theta, double delta_edge) {
  const Quat q(Eigen::AngleAxisd(theta, Vec3::UnitX()));
  const Vec3 e = q * Vec3(0, -kH, -kH);
  return poseGrain(cube, Vec3(0, 0, kH + 2 * kR - delta_edge - e.z()), q, kR);
}

double normalForce(const PatchManifold& m) {
  Vec3 f, t;
  forceOnB(m, Vec3::Zero(), f, t);
  return f.z();
}

// The hand-over from the patch to the features at kPatchAngleTol, for a face led by its lowest edge at a
// fixed overlap. The patch is then a strip whose overlap falls from delta at the edge to 0, mean delta / 2;
// the features see the edge's ends at delta. So the unblended law jumps by 2x (pinned here, so the number in
// docs/patch-contacts.md 4 is checked), and the blend of patchBlendWeight is continuous.
TEST(Patch, HandOverToFeaturesAtTheAngleTolerance) {
  const PatchShapeData cube = cubeShape();
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const double delta = 0.01;
  const PosedGrain below = edgeLedCube(cube, kPatchAngleTol * (1 - 1e-6), delta);
  const PosedGrain above = edgeLedCube(cube, kPatchAngleTol * (1 + 1e-6), delta);
  const PatchManifold m_below = computePatchManifold(a.view(), below.view());
  const PatchManifold m_above = computePatchManifold(a.view(), above.view());
  ASSERT_EQ(m_below.kind, ManifoldKind::kFaceFace);
  ASSERT_EQ(m_above.kind, ManifoldKind::kFeatures);
  EXPECT_NEAR(m_below.face_angle_rad, kPatchAngleTol, 1e-6);
  const double f_patch = normalForce(m_below);
  const double f_feat = normalForce(m_above);
  std::printf("at the angle tolerance: patch %.4f k delta, features %.4f k delta\n", f_patch / (kKn * delta),
              f_feat / (kKn * delta));
  EXPECT_NEAR(f_patch / f_feat, 0.5, 0.01);
  // Blended: beta = 0 at the tolerance, so the force there is the features' on both sides.
  const PatchManifold f_below = featureManifold(a.view(), below.view());
  ASSERT_EQ(f_below.kind, ManifoldKind::kFeatures);
  const double beta = patchBlendWeight(m_below.face_angle_rad);
  EXPECT_LT(beta, 1e-5);
  const double blended = beta * f_patch + (1 - beta) * normalForce(f_below);
  EXPECT_NEAR(blended, f_feat, 1e-4 * f_feat);
  // Below half the tolerance the patch alone acts.
  EXPECT_EQ(patchBlendWeight(0.5 * kPatchAngleTol), 1.0);
  EXPECT_EQ(patchBlendWeight(0.0), 1.0);
}

// The contact loop's cached path: fullWeightFacePatchOf is faceFacePatchOf followed by patchBlendWeight >= 1,
// with the same bits, over a sweep of tilts through the full-weight limit kPatchAngleTol / 2 (its angle
// test skips atan2 outside a band about the limit, and the clip for pairs past it).
TEST(Patch, FullWeightPatchOfIsThePatchAtFullWeight) {
  const PatchShapeData cube = cubeShape();
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const PatchManifold ref = computePatchManifold(a.view(), tiltedCube(cube, 0.0, 0.01).view());
  ASSERT_EQ(ref.kind, ManifoldKind::kFaceFace);
  const double lo = 0.5 * kPatchAngleTol;
  std::vector<double> thetas = {lo * (1 - 1e-12), lo, lo * (1 + 1e-12), 0.9 * lo, 1.1 * lo, kPatchAngleTol};
  for (int k = 0; k <= 60; ++k) thetas.push_back(1.2 * kPatchAngleTol * k / 60.0);
  int full = 0, not_full = 0;
  for (const double theta : thetas) {
    const PosedGrain b = tiltedCube(cube, theta, 0.01, Vec3(0.05, -0.03, 0.0));
    PatchManifold m_ref, m_new;
    const bool ok_ref = faceFacePatchOf(a.view(), ref.face_a, b.view(), ref.face_b, m_ref) &&
                        patchBlendWeight(m_ref.face_angle_rad) >= 1.0;
    const bool ok_new = fullWeightFacePatchOf(a.view(), ref.face_a, b.view(), ref.face_b, m_new);
    ASSERT_EQ(ok_ref, ok_new) << "theta " << theta;
    if (!ok_new) {
      ++not_full;
      continue;
    }
    ++full;
    EXPECT_EQ(m_new.kind, m_ref.kind);
    EXPECT_EQ(m_new.count, m_ref.count);
    EXPECT_EQ(m_new.area, m_ref.area);
    EXPECT_EQ(m_new.mean_overlap, m_ref.mean_overlap);
    EXPECT_EQ((m_new.normal - m_ref.normal).norm(), 0.0);
    EXPECT_EQ((m_new.centroid - m_ref.centroid).norm(), 0.0);
    for (int i = 0; i < m_ref.count; ++i) {
      EXPECT_EQ((m_new.points[i].point - m_ref.points[i].point).norm(), 0.0);
      EXPECT_EQ(m_new.points[i].overlap, m_ref.points[i].overlap);
      EXPECT_EQ(m_new.points[i].weight, m_ref.points[i].weight);
    }
    EXPECT_LE(m_new.face_angle_rad, lo);
  }
  EXPECT_GT(full, 20);
  EXPECT_GT(not_full, 20);
}

TEST(Patch, CubeEdgeOnFaceUsesTheFallback) {
  const PatchShapeData cube = cubeShape();
  const double delta = 0.01;
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  // Rotated 45 degrees about x, B's lowest edge runs along x at height h sqrt(2) below its centre.
  const Quat q(Eigen::AngleAxisd(kPi / 4, Vec3::UnitX()));
  const PosedGrain b = poseGrain(cube, Vec3(0, 0, kH + 2 * kR - delta + kH * std::sqrt(2.0)), q, kR);
  PatchManifold unused;
  EXPECT_FALSE(faceFacePatch(a.view(), b.view(), unused)) << "45 degrees is no face pair";
  const PatchManifold m = computePatchManifold(a.view(), b.view());
  ASSERT_EQ(m.kind, ManifoldKind::kFeatures);
  // The edge's two ends (each found as a vertex-face and two edge-edge pairs) reduce to two points.
  ASSERT_EQ(m.count, 2);
  EXPECT_NEAR(weightSum(m), 1.0, 1e-15);
  EXPECT_NEAR(std::abs(m.points[0].point.x() - m.points[1].point.x()), 2 * kH, 1e-12);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(m.points[i].overlap, delta, 1e-12);
    EXPECT_NEAR(m.points[i].weight, 0.5, 1e-12);
    EXPECT_NEAR((m.points[i].normal - Vec3::UnitZ()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(m.points[i].point.z(), kH + kR - 0.5 * delta, 1e-12);
  }
  EXPECT_EQ(m.area, 0.0);
}

TEST(Patch, CubeCornerOnFaceIsOnePoint) {
  const PatchShapeData cube = cubeShape();
  const double delta = 0.003;
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  // The rotation taking the body diagonal (1, 1, 1) to -z puts a corner at the bottom, sqrt(3) h below.
  const Quat q = Quat::FromTwoVectors(Vec3(1, 1, 1).normalized(), -Vec3::UnitZ());
  const PosedGrain b = poseGrain(cube, Vec3(0.1, -0.2, kH + 2 * kR - delta + kH * std::sqrt(3.0)), q, kR);
  const PatchManifold m = computePatchManifold(a.view(), b.view());
  ASSERT_EQ(m.kind, ManifoldKind::kFeatures);
  ASSERT_EQ(m.count, 1);
  EXPECT_NEAR(m.points[0].overlap, delta, 1e-12);
  EXPECT_EQ(m.points[0].weight, 1.0);
  EXPECT_NEAR((m.points[0].point - Vec3(0.1, -0.2, kH + kR - 0.5 * delta)).norm(), 0.0, 1e-12);
}

TEST(Patch, ApartIsNone) {
  const PatchShapeData cube = cubeShape();
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const PosedGrain b = poseGrain(cube, Vec3(0, 0, 2 * kH + 2 * kR + 1e-9), Quat::Identity(), kR);
  EXPECT_EQ(computePatchManifold(a.view(), b.view()).kind, ManifoldKind::kNone);
  // Turned, B reaches down by at most its half diagonal sqrt(3) h.
  const PosedGrain c = poseGrain(cube, Vec3(0, 0, kH * (1 + std::sqrt(3.0)) + 2 * kR + 1e-9),
                                 Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())), kR);
  EXPECT_EQ(computePatchManifold(a.view(), c.view()).kind, ManifoldKind::kNone);
}

void expectSwapSymmetric(const PosedGrain& a, const PosedGrain& b, ManifoldKind kind, const char* what) {
  const PatchManifold ab = computePatchManifold(a.view(), b.view());
  const PatchManifold ba = computePatchManifold(b.view(), a.view());
  ASSERT_EQ(ab.kind, kind) << what;
  ASSERT_EQ(ba.kind, kind) << what;
  EXPECT_NEAR(ab.area, ba.area, 1e-12) << what;
  EXPECT_NEAR((ab.normal + ba.normal).norm(), 0.0, 1e-12) << what;
  EXPECT_NEAR((ab.centroid - ba.centroid).norm(), 0.0, 1e-12) << what;
  EXPECT_TRUE(samePoints(ab, ba, 1e-12)) << what;
  for (int i = 0; i < ab.count; ++i) {
    // Each point's normal flips too.
    for (int j = 0; j < ba.count; ++j) {
      if ((ab.points[i].point - ba.points[j].point).norm() < 1e-12) {
        EXPECT_NEAR((ab.points[i].normal + ba.points[j].normal).norm(), 0.0, 1e-12) << what;
      }
    }
  }
}

TEST(Patch, SwapGivesTheSamePatchWithOppositeNormal) {
  const PatchShapeData cube = cubeShape();
  const PatchShapeData small = cubeShape(0.3);
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const Quat tilt(Eigen::AngleAxisd(0.01, Vec3(1, 0.4, 0).normalized()));
  const PosedGrain b = poseGrain(small, Vec3(0.25, -0.1, kH + 0.3 + 2 * kR - 0.006), tilt, kR);
  expectSwapSymmetric(a, b, ManifoldKind::kFaceFace, "tilted small cube on a face");
  const PosedGrain c = poseGrain(cube, Vec3(0, 0, 2 * kH + 2 * kR - 0.01), Quat::Identity(), kR);
  expectSwapSymmetric(a, c, ManifoldKind::kFaceFace, "aligned cubes");
  // A generic edge-edge contact: B turned about z and tipped so one edge crosses one of A's top edges.
  const Quat cross_q =
      Quat(Eigen::AngleAxisd(0.7, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(kPi / 4, Vec3::UnitX()));
  const PosedGrain d =
      poseGrain(cube, Vec3(0.45, 0.0, kH + 2 * kR - 0.004 + kH * std::sqrt(2.0)), cross_q, kR);
  expectSwapSymmetric(a, d, ManifoldKind::kFeatures, "edge across an edge");
}

TEST(Patch, InvariantUnderARigidMotionOfBoth) {
  const PatchShapeData cube = cubeShape();
  const PatchShapeData small = cubeShape(0.3);
  const Quat tilt(Eigen::AngleAxisd(0.01, Vec3(1, 0.4, 0).normalized()));
  const Vec3 xb(0.25, -0.1, kH + 0.3 + 2 * kR - 0.006);
  const Quat cross_q =
      Quat(Eigen::AngleAxisd(0.7, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(kPi / 4, Vec3::UnitX()));
  const Vec3 xd(0.45, 0.0, kH + 2 * kR - 0.004 + kH * std::sqrt(2.0));
  const Quat g(Eigen::AngleAxisd(1.1, Vec3(-0.3, 0.8, 0.5).normalized()));
  const Vec3 t(3.0, -7.0, 1.5);
  struct Case {
    const PatchShapeData* shape_b;
    Vec3 x;
    Quat q;
  };
  for (const Case& c : {Case{&small, xb, tilt}, Case{&cube, xd, cross_q}}) {
    const PosedGrain a0 = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
    const PosedGrain b0 = poseGrain(*c.shape_b, c.x, c.q, kR);
    const PosedGrain a1 = poseGrain(cube, t, g, kR);
    const PosedGrain b1 = poseGrain(*c.shape_b, t + g * c.x, g * c.q, kR);
    const PatchManifold m0 = computePatchManifold(a0.view(), b0.view());
    const PatchManifold m1 = computePatchManifold(a1.view(), b1.view());
    ASSERT_NE(m0.kind, ManifoldKind::kNone);
    ASSERT_EQ(m0.kind, m1.kind);
    EXPECT_NEAR(m0.area, m1.area, 1e-12);
    EXPECT_NEAR((g * m0.normal - m1.normal).norm(), 0.0, 1e-12);
    EXPECT_NEAR((t + g * m0.centroid - m1.centroid).norm(), 0.0, 1e-12);
    PatchManifold moved = m0;
    for (int i = 0; i < moved.count; ++i) moved.points[i].point = t + g * m0.points[i].point;
    EXPECT_TRUE(samePoints(m1, moved, 1e-11));
  }
}

// ---- Voronoi neighbours ------------------------------------------------------------------------------

struct VoronoiGrains {
  std::vector<PatchShapeData> shapes;
  std::vector<PosedGrain> posed;
  std::vector<double> face_area_max;  // per grain, the largest core face [m^2]
  double d = 0.0, r_s = 0.0;
};

double polygonArea(const ConvexPolyhedron& p, const std::vector<int>& ring) {
  Vec3 s = Vec3::Zero();
  for (std::size_t k = 0; k < ring.size(); ++k)
    s += p.vertices[ring[k]].cross(p.vertices[ring[(k + 1) % ring.size()]]);
  return 0.5 * s.norm();
}

// A jittered column (q = 0) with the paper's r_s = 0.05 d, posed as built: world frame = the generator's.
// Contact radius r_s (1 + excess): neighbours whose cores sit exactly 2 r_s apart overlap by 2 excess r_s.
VoronoiGrains voronoiGrains(double excess, double regularity = 0.0) {
  VoronoiColumnDef def;
  def.d = 0.002;
  def.radius = 3.0 * def.d;
  def.height = 4.0 * def.d;
  def.kept_fraction = 0.8;
  def.regularity = regularity;
  def.sphero_radius = 0.05 * def.d;
  def.seed = 11;
  const VoronoiColumn col = generateVoronoiColumn(def);
  VoronoiGrains g;
  g.d = def.d;
  g.r_s = def.sphero_radius;
  g.shapes.reserve(col.grains.size());
  for (const VoronoiGrainGeom& geom : col.grains) {
    const BodyFrameGrain bf = toBodyFrame(geom.cell, geom.core);
    PatchShapeResult r = makePatchShape(bf.core_body);
    EXPECT_TRUE(r.shape.has_value()) << r.error;
    if (!r.shape) continue;
    g.shapes.push_back(*r.shape);
    double amax = 0.0;
    for (const auto& ring : bf.core_body.faces) amax = std::max(amax, polygonArea(bf.core_body, ring));
    g.face_area_max.push_back(amax);
    g.posed.push_back(
        poseGrain(g.shapes.back(), bf.position, bf.orientation, def.sphero_radius * (1 + excess)));
  }
  for (std::size_t i = 0; i < g.posed.size(); ++i)
    g.posed[i].shape = &g.shapes[i].view();  // reserve kept them put
  return g;
}

double faceArea(const PosedCore& c, int f) {
  const PatchShape& s = *c.shape;
  Vec3 sum = Vec3::Zero();
  for (int k = s.face_begin[f]; k < s.face_begin[f + 1]; ++k) {
    const int next = k + 1 == s.face_begin[f + 1] ? s.face_begin[f] : k + 1;
    sum += c.vert[s.face_vert[k]].cross(c.vert[s.face_vert[next]]);
  }
  return 0.5 * sum.norm();
}

class PatchVoronoiByRegularity : public ::testing::TestWithParam<double> {};

// q = 0: jittered cells; q = 1: the cubic lattice, where every patch is an isotropic square or rectangle.
TEST_P(PatchVoronoiByRegularity, NeighbouringCellsMeetInOnePatch) {
  const double excess = 0.01;
  const VoronoiGrains g = voronoiGrains(excess, GetParam());
  ASSERT_GT(g.posed.size(), 50u);
  const double delta = 2 * excess * g.r_s;  // the overlap of coincident faces
  int face_face = 0, features = 0;
  for (std::size_t i = 0; i < g.posed.size(); ++i) {
    for (std::size_t j = i + 1; j < g.posed.size(); ++j) {
      const PosedCore a = g.posed[i].view(), b = g.posed[j].view();
      PatchPolygon poly;
      const PatchManifold m = computePatchManifold(a, b, nullptr, &poly);
      if (m.kind == ManifoldKind::kNone) continue;
      EXPECT_NEAR(weightSum(m), 1.0, 1e-14);
      if (m.kind == ManifoldKind::kFeatures) {
        ++features;
        continue;
      }
      ++face_face;
      EXPECT_LE(m.area, std::min(faceArea(a, m.face_a), faceArea(b, m.face_b)) * (1 + 1e-9));
      EXPECT_GT(m.area, 0.0);
      // Coincident faces: the normal is the faces' own, the overlap uniform.
      EXPECT_GT(-a.face_normal[m.face_a].dot(b.face_normal[m.face_b]), 1 - 1e-12);
      EXPECT_NEAR((m.normal - a.face_normal[m.face_a]).norm(), 0.0, 1e-9);
      for (int k = 0; k < m.count; ++k) EXPECT_NEAR(m.points[k].overlap, delta, 1e-6 * delta);
      // Every point inside the patch polygon (CCW about the normal).
      for (int k = 0; k < m.count; ++k) {
        for (int e = 0; e < poly.count; ++e) {
          const Vec3& p = poly.vert[e];
          const Vec3& q = poly.vert[(e + 1) % poly.count];
          EXPECT_GE((q - p).cross(m.points[k].point - p).dot(m.normal), -1e-12 * g.d * g.d);
        }
      }
    }
  }
  std::printf("Voronoi column (q %.1f, seed 11, %zu grains): %d face-face patches, %d feature manifolds\n",
              GetParam(), g.posed.size(), face_face, features);
  // Cells of a tessellation meet face to face: nearly every touching pair is a patch (the rest are cells
  // whose shared face vanished in the erosion and which now touch at an edge or a corner).
  EXPECT_GT(face_face, 3 * features);
  EXPECT_GT(face_face, 100);
}

INSTANTIATE_TEST_SUITE_P(Regularity, PatchVoronoiByRegularity, ::testing::Values(0.0, 1.0));

// The hot path allocates nothing: every buffer is a fixed-size stack array (patch.h bounds).
TEST(PatchVoronoi, ManifoldMakesNoHeapAllocation) {
  const VoronoiGrains g = voronoiGrains(0.01);
  const PatchShapeData cube = cubeShape();
  const PosedGrain a = poseGrain(cube, Vec3::Zero(), Quat::Identity(), kR);
  const Quat q(Eigen::AngleAxisd(kPi / 4, Vec3::UnitX()));
  const PosedGrain b = poseGrain(cube, Vec3(0, 0, kH + 2 * kR - 0.01 + kH * std::sqrt(2.0)), q, kR);
  std::vector<PosedCore> views;
  for (const PosedGrain& p : g.posed) views.push_back(p.view());
  PatchPolygon poly;
  CandidateCounts counts;
  int kinds[3] = {0, 0, 0};
  const long long before = allocationCount();
  for (std::size_t i = 0; i < views.size(); ++i) {
    for (std::size_t j = i + 1; j < views.size(); ++j) {
      ++kinds[static_cast<int>(computePatchManifold(views[i], views[j], &counts, &poly).kind)];
      countCandidates(views[i], views[j], 0.1 * g.d, counts);
    }
  }
  ++kinds[static_cast<int>(computePatchManifold(a.view(), b.view()).kind)];  // the feature fallback
  const long long after = allocationCount();
  EXPECT_EQ(after - before, 0);
  {
    std::vector<int> probe(16);  // the counter is live: one allocation must register
    EXPECT_EQ(allocationCount(), after + 1) << probe.size();
  }
  EXPECT_GT(kinds[static_cast<int>(ManifoldKind::kFaceFace)], 0);
  EXPECT_GT(kinds[static_cast<int>(ManifoldKind::kFeatures)], 0);
}

// Brute-force counts: every vertex-face (both ways) and edge-edge pair by exact distance.
void bruteForce(const PosedCore& a, const PosedCore& b, double reach, long long& vf, long long& ee) {
  const PatchShape& sa = *a.shape;
  const PatchShape& sb = *b.shape;
  auto vfCount = [&](const PosedCore& pv, const PosedCore& pf) {
    for (std::size_t v = 0; v < pv.shape->vert.size(); ++v) {
      for (std::size_t f = 0; f + 1 < pf.shape->face_begin.size(); ++f) {
        const int f0 = pf.shape->face_begin[f];
        const Vec3 cp = closestPointPolygon(pv.vert[v], pf.vert, &pf.shape->face_vert[f0],
                                            pf.shape->face_begin[f + 1] - f0, pf.face_normal[f]);
        const double dist = (cp - pv.vert[v]).norm();
        if (dist < reach && dist > 1e-300) ++vf;
      }
    }
  };
  vfCount(a, b);
  vfCount(b, a);
  for (const auto& ea : sa.edge) {
    for (const auto& eb : sb.edge) {
      Vec3 ca, cb;
      closestSegmentSegment(a.vert[ea[0]], a.vert[ea[1]], b.vert[eb[0]], b.vert[eb[1]], ca, cb);
      const double dist = (cb - ca).norm();
      if (dist < reach && dist > 1e-300) ++ee;
    }
  }
}

// The separating planes the contact loop caches (docs/patch-contacts.md 4, "Temporal coherence") are
// sound: where computePatchManifold reports one, no feature pair of the two cores is within the reach it
// claims (brute force), separatedByPlane confirms it on the same pose, and it no longer holds once the
// grains are pushed together. Both kinds occur in a packing: face planes (neighbours across a shared face
// just apart) and axes (diagonal neighbours apart across an edge or a corner).
TEST(PatchVoronoi, SeparatingPlanesAreSound) {
  const VoronoiGrains g = voronoiGrains(-0.02);  // contact radius 0.98 r_s: shared faces 0.04 r_s apart
  int faces = 0, axes = 0, none = 0;
  for (std::size_t i = 0; i < g.posed.size(); ++i) {
    for (std::size_t j = i + 1; j < g.posed.size(); ++j) {
      const PosedCore a = g.posed[i].view(), b = g.posed[j].view();
      const double reach = a.r_s + b.r_s;
      if ((a.center - b.center).norm() >= a.shape->reach + b.shape->reach + reach) continue;
      SeparatingPlane sep;
      const PatchManifold m = computePatchManifold(a, b, nullptr, nullptr, &sep);
      if (sep.side < 0) {
        ++none;
        continue;
      }
      EXPECT_EQ(m.kind, ManifoldKind::kNone);
      EXPECT_TRUE(separatedByPlane(a, b, sep));
      long long vf = 0, ee = 0;
      bruteForce(a, b, sep.side == 2 ? kPatchReachFactor * reach : reach, vf, ee);
      EXPECT_EQ(vf + ee, 0) << "grains " << i << ", " << j << " side " << sep.side;
      (sep.side == 2 ? axes : faces) += 1;
      // Pushed together along the line of centres until the cores meet: the plane must fail.
      PosedGrain moved = g.posed[j];
      const Vec3 shift = (a.center - b.center).normalized() * (2.0 * reach + 0.5 * g.d);
      for (Vec3& v : moved.vert) v += shift;
      for (Vec3& c : moved.face_center) c += shift;
      moved.x += shift;
      long long vf2 = 0, ee2 = 0;
      bruteForce(a, moved.view(), reach, vf2, ee2);
      if (vf2 + ee2 > 0) {
        EXPECT_FALSE(separatedByPlane(a, moved.view(), sep));
      }
    }
  }
  std::printf("separating planes: %d face planes, %d axes, %d close pairs without one\n", faces, axes, none);
  EXPECT_GT(faces, 100);
  EXPECT_GT(axes, 0);
}

void printCounts(const char* what, const CandidateCounts& c) {
  auto pct = [](long long n, long long total) { return total > 0 ? 100.0 * n / total : 0.0; };
  std::printf("%s: %lld grain pairs (%lld rejected by bounding balls)\n", what, c.grain_pairs,
              c.grain_rejected);
  std::printf(
      "  vertex-face %lld: outcode %lld (%.1f%%), plane %lld (%.2f%%), face ball %lld (%.2f%%), touching "
      "%lld\n",
      c.vf_total, c.vf_after_outcode, pct(c.vf_after_outcode, c.vf_total), c.vf_after_plane,
      pct(c.vf_after_plane, c.vf_total), c.vf_after_sphere, pct(c.vf_after_sphere, c.vf_total),
      c.vf_touching);
  std::printf("  edge-edge %lld: outcode %lld (%.1f%%), edge balls %lld (%.2f%%), touching %lld\n",
              c.ee_total, c.ee_after_outcode, pct(c.ee_after_outcode, c.ee_total), c.ee_after_sphere,
              pct(c.ee_after_sphere, c.ee_total), c.ee_touching);
  std::printf("  face-face %lld: outcode %lld (%.1f%%), opposed %lld, face balls %lld, patch %lld\n",
              c.ff_total, c.ff_after_outcode, pct(c.ff_after_outcode, c.ff_total), c.ff_after_normal,
              c.ff_after_sphere, c.ff_patch);
}

// The micro-benchmark of docs/patch-contacts.md 5: how many feature pairs each cull level rejects for the
// grain pairs a broad phase would list (centre distance below the bounding balls plus the skin), at the
// contact reach (skin 0) and at the list-build reach (skin 0.1 d). The asserts are soundness only: the culls
// must keep every pair that the brute force finds touching. Counts and one timing ratio are printed.
TEST(PatchVoronoi, CullingIsSoundAndItsRejectionsArePrinted) {
  const VoronoiGrains g = voronoiGrains(0.01);
  for (const double margin : {0.0, 0.1 * g.d}) {
    CandidateCounts counts;
    long long vf_brute = 0, ee_brute = 0;
    for (std::size_t i = 0; i < g.posed.size(); ++i) {
      for (std::size_t j = i + 1; j < g.posed.size(); ++j) {
        const PosedCore a = g.posed[i].view(), b = g.posed[j].view();
        const double reach = a.r_s + b.r_s + margin;
        const double listed = a.shape->reach + b.shape->reach + reach;
        if ((a.center - b.center).squaredNorm() >= listed * listed) continue;  // not a broad-phase pair
        countCandidates(a, b, margin, counts);
        bruteForce(a, b, reach, vf_brute, ee_brute);
      }
    }
    char what[96];
    std::snprintf(what, sizeof what, "listed Voronoi pairs, reach 2 r_s (1.01) + %.2f d", margin / g.d);
    printCounts(what, counts);
    EXPECT_EQ(counts.vf_touching, vf_brute) << "a cull dropped a touching vertex-face pair";
    EXPECT_EQ(counts.ee_touching, ee_brute) << "a cull dropped a touching edge-edge pair";
    EXPECT_GT(counts.vf_touching + counts.ee_touching, 0);
    // The culls must be worth having: the exact routines see a small part of the pairs.
    EXPECT_LT(counts.vf_after_sphere + counts.ee_after_sphere, (counts.vf_total + counts.ee_total) / 5);
  }
  // One timing ratio in one sitting (printed, not asserted): the whole patch manifold against the brute-force
  // exact distances of every feature pair, over the contact pairs.
  std::vector<std::pair<int, int>> pairs;
  for (std::size_t i = 0; i < g.posed.size(); ++i)
    for (std::size_t j = i + 1; j < g.posed.size(); ++j)
      if (computePatchManifold(g.posed[i].view(), g.posed[j].view()).kind != ManifoldKind::kNone)
        pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  using Clock = std::chrono::steady_clock;
  double sink = 0.0;
  const auto t0 = Clock::now();
  for (int rep = 0; rep < 20; ++rep)
    for (const auto& [i, j] : pairs)
      sink += computePatchManifold(g.posed[i].view(), g.posed[j].view()).mean_overlap;
  const auto t1 = Clock::now();
  long long vf = 0, ee = 0;
  for (int rep = 0; rep < 20; ++rep)
    for (const auto& [i, j] : pairs)
      bruteForce(g.posed[i].view(), g.posed[j].view(), g.posed[i].r_s + g.posed[j].r_s, vf, ee);
  const auto t2 = Clock::now();
  const double patch_us = std::chrono::duration<double, std::micro>(t1 - t0).count() / (20.0 * pairs.size());
  const double brute_us = std::chrono::duration<double, std::micro>(t2 - t1).count() / (20.0 * pairs.size());
  std::printf(
      "touching pairs %zu: patch manifold %.2f us/pair, all feature pairs exact %.2f us/pair (ratio %.1f)"
      " [sink %g, %lld]\n",
      pairs.size(), patch_us, brute_us, brute_us / patch_us, sink, vf + ee);
}

}  // namespace
}  // namespace runout::engine
