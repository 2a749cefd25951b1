#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "engine/shape/polyhedron_ops.h"

namespace runout::engine {
namespace {

ConvexPolyhedron cornerTetrahedron(double a, double b, double c, const Vec3& shift) {
  ConvexPolyhedron t;
  t.vertices = {shift, shift + Vec3(a, 0, 0), shift + Vec3(0, b, 0), shift + Vec3(0, 0, c)};
  t.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return t;
}

ConvexPolyhedron transformed(const ConvexPolyhedron& p, const Quat& q, const Vec3& t) {
  ConvexPolyhedron out = p;
  for (Vec3& v : out.vertices) v = q * v + t;
  return out;
}

// Every vertex of a has a vertex of b within tol, and the other way round.
bool sameVertexSet(const ConvexPolyhedron& a, const ConvexPolyhedron& b, double tol) {
  auto covered = [tol](const ConvexPolyhedron& x, const ConvexPolyhedron& y) {
    for (const Vec3& v : x.vertices) {
      bool found = false;
      for (const Vec3& w : y.vertices) found = found || (v - w).norm() <= tol;
      if (!found) return false;
    }
    return true;
  };
  return covered(a, b) && covered(b, a);
}

TEST(PolyhedronOps, BoxMassPropertiesMatchClosedForm) {
  const Vec3 lo(-1.0, 2.0, 10.0);
  const Vec3 hi(1.0, 5.0, 14.0);  // sides 2, 3, 4
  const ConvexPolyhedron box = makeBox(lo, hi);
  ASSERT_TRUE(isConvexValid(box, 1e-12));
  const MassProps m = massProperties(box);
  const double v = 24.0;
  EXPECT_NEAR(m.volume, v, 1e-12);
  EXPECT_NEAR((m.centroid - Vec3(0.0, 3.5, 12.0)).norm(), 0.0, 1e-12);
  Mat3 expected = Mat3::Zero();
  expected.diagonal() << v * (9 + 16) / 12.0, v * (4 + 16) / 12.0, v * (4 + 9) / 12.0;
  EXPECT_NEAR((m.inertia - expected).norm(), 0.0, 1e-10);
}

TEST(PolyhedronOps, TetrahedronMassPropertiesMatchClosedForm) {
  const double a = 1.0, b = 2.0, c = 3.0;
  const ConvexPolyhedron t = cornerTetrahedron(a, b, c, Vec3(10.0, -5.0, 3.0));
  ASSERT_TRUE(isConvexValid(t, 1e-12));
  const MassProps m = massProperties(t);
  const double v = a * b * c / 6.0;
  EXPECT_NEAR(m.volume, v, 1e-12);
  EXPECT_NEAR((m.centroid - Vec3(10.0 + a / 4, -5.0 + b / 4, 3.0 + c / 4)).norm(), 0.0, 1e-12);
  // Right-corner tetrahedron about its centroid: I_xx = 3 V (b^2 + c^2) / 80, I_xy = V a b / 80.
  Mat3 expected;
  expected << 3 * v * (b * b + c * c) / 80, v * a * b / 80, v * a * c / 80,  //
      v * a * b / 80, 3 * v * (a * a + c * c) / 80, v * b * c / 80,          //
      v * a * c / 80, v * b * c / 80, 3 * v * (a * a + b * b) / 80;
  EXPECT_NEAR((m.inertia - expected).norm(), 0.0, 1e-12);
}

TEST(PolyhedronOps, FacePlanesOfBoxAreOutwardAndThroughFaces) {
  const ConvexPolyhedron box = makeBox(Vec3(0, 0, 0), Vec3(1, 2, 3));
  const std::vector<Plane> planes = facePlanes(box);
  ASSERT_EQ(planes.size(), 6u);
  Vec3 sum_n = Vec3::Zero();
  for (const Plane& p : planes) {
    EXPECT_NEAR(p.n.norm(), 1.0, 1e-15);
    EXPECT_NEAR(p.n.cwiseAbs().maxCoeff(), 1.0, 1e-15);
    // The centre (0.5, 1, 1.5) is at half the box extent behind each face.
    EXPECT_NEAR(p.c - p.n.dot(Vec3(0.5, 1.0, 1.5)), 0.5 * p.n.cwiseAbs().dot(Vec3(1, 2, 3)), 1e-15);
    sum_n += p.n;
  }
  EXPECT_NEAR(sum_n.norm(), 0.0, 1e-15);
}

TEST(PolyhedronOps, ClipThroughVertexEdgeOrFaceKeepsPolyhedron) {
  const ConvexPolyhedron cube = makeBox(Vec3::Zero(), Vec3::Ones());
  const Vec3 diag = Vec3::Ones().normalized();
  // Planes that touch the cube only in a vertex, an edge or a face leave it as it is.
  for (const Plane& p : {Plane{diag, std::sqrt(3.0)}, Plane{Vec3(1, 1, 0).normalized(), std::sqrt(2.0)},
                         Plane{Vec3::UnitX(), 1.0}}) {
    const auto out = clipByPlane(cube, p);
    ASSERT_TRUE(out);
    EXPECT_EQ(out->vertices.size(), 8u);
    EXPECT_EQ(out->faces.size(), 6u);
    EXPECT_NEAR(massProperties(*out).volume, 1.0, 1e-14);
  }
  // Through three vertices: the corner (1,1,1) goes, the cap is the triangle on the three.
  const auto corner = clipByPlane(cube, Plane{diag, 2.0 / std::sqrt(3.0)});
  ASSERT_TRUE(corner);
  EXPECT_TRUE(isConvexValid(*corner, 1e-12));
  EXPECT_EQ(corner->vertices.size(), 7u);
  EXPECT_EQ(corner->faces.size(), 7u);
  EXPECT_NEAR(massProperties(*corner).volume, 1.0 - 1.0 / 6.0, 1e-14);
  // Through two opposite edges: a triangular prism.
  const auto prism = clipByPlane(cube, Plane{Vec3(1, 1, 0).normalized(), 1.0 / std::sqrt(2.0)});
  ASSERT_TRUE(prism);
  EXPECT_TRUE(isConvexValid(*prism, 1e-12));
  EXPECT_EQ(prism->vertices.size(), 6u);
  EXPECT_EQ(prism->faces.size(), 5u);
  EXPECT_NEAR(massProperties(*prism).volume, 0.5, 1e-14);
  // Touching from outside, or cutting off everything: nothing of positive volume is left.
  EXPECT_FALSE(clipByPlane(cube, Plane{Vec3::UnitX(), 0.0}));
  EXPECT_FALSE(clipByPlane(cube, Plane{-diag, -std::sqrt(3.0)}));
}

TEST(PolyhedronOps, RandomClipsStayValidAndSplitVolume) {
  std::mt19937_64 rng(7);
  auto u = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  ConvexPolyhedron poly = makeBox(Vec3(-1, -1, -1), Vec3(1, 1, 1));
  int cuts = 0;
  for (int k = 0; k < 200; ++k) {
    const Vec3 n = Vec3(u() - 0.5, u() - 0.5, u() - 0.5).normalized();
    // Half of the planes go exactly through a current vertex (the hard case), the rest at random depth.
    const double c = (k % 2 == 0) ? n.dot(poly.vertices[rng() % poly.vertices.size()]) : 0.3 + 0.7 * u();
    const auto in = clipByPlane(poly, Plane{n, c});
    const auto out = clipByPlane(poly, Plane{-n, -c});
    const double v = massProperties(poly).volume;
    const double v_in = in ? massProperties(*in).volume : 0.0;
    const double v_out = out ? massProperties(*out).volume : 0.0;
    EXPECT_NEAR(v_in + v_out, v, 1e-12 * v) << "plane " << k;
    EXPECT_TRUE(!in || isConvexValid(*in, 1e-9)) << "plane " << k;
    EXPECT_TRUE(!out || isConvexValid(*out, 1e-9)) << "plane " << k;
    if (in && v_in > 0.05) {
      cuts += v_in < v;
      poly = *in;
    }
  }
  EXPECT_GT(cuts, 20);
}

TEST(PolyhedronOps, IsConvexValidRejectsBrokenPolyhedra) {
  const ConvexPolyhedron cube = makeBox(Vec3::Zero(), Vec3::Ones());
  ASSERT_TRUE(isConvexValid(cube, 1e-12));
  ConvexPolyhedron flipped = cube;
  std::reverse(flipped.faces[0].begin(), flipped.faces[0].end());
  EXPECT_FALSE(isConvexValid(flipped, 1e-12));
  ConvexPolyhedron open = cube;
  open.faces.pop_back();
  EXPECT_FALSE(isConvexValid(open, 1e-12));
  ConvexPolyhedron bent = cube;
  bent.vertices[7] += Vec3(0.1, 0.1, 0.1);  // faces through vertex 7 no longer planar, cube not convex
  EXPECT_FALSE(isConvexValid(bent, 1e-12));
  ConvexPolyhedron dented = cube;
  dented.vertices[7] -= Vec3(0.1, 0.1, 0.1);
  EXPECT_FALSE(isConvexValid(dented, 1e-12));
}

TEST(PolyhedronOps, ErodeThenDilateCubeGivesCubeBack) {
  const ConvexPolyhedron cube = makeBox(Vec3(0.3, -0.2, 1.0), Vec3(1.3, 0.8, 2.0));
  const auto core = erode(cube, 0.1);
  ASSERT_TRUE(core);
  EXPECT_TRUE(sameVertexSet(*core, makeBox(Vec3(0.4, -0.1, 1.1), Vec3(1.2, 0.7, 1.9)), 1e-12));
  const auto back = dilateSharp(*core, 0.1);
  ASSERT_TRUE(back);
  EXPECT_TRUE(isConvexValid(*back, 1e-12));
  EXPECT_TRUE(sameVertexSet(*back, cube, 1e-9 * std::sqrt(3.0)));
}

TEST(PolyhedronOps, ErodeBeyondHalfThicknessIsEmpty) {
  const ConvexPolyhedron slab = makeBox(Vec3::Zero(), Vec3(1.0, 1.0, 0.1));
  EXPECT_TRUE(erode(slab, 0.04));
  EXPECT_FALSE(erode(slab, 0.05));  // flat: no volume left
  EXPECT_FALSE(erode(slab, 0.06));
  const auto tetra_core = erode(cornerTetrahedron(1, 1, 1, Vec3::Zero()), 0.1);
  ASSERT_TRUE(tetra_core);
  EXPECT_EQ(tetra_core->vertices.size(), 4u);
  // The inradius of the unit corner tetrahedron is 1 / (3 + sqrt 3) = 0.211.
  EXPECT_FALSE(erode(cornerTetrahedron(1, 1, 1, Vec3::Zero()), 0.22));
}

TEST(PolyhedronOps, SpheroVolumeOfBoxMatchesClosedForm) {
  const double r = 0.05;
  const double l = 1.0;
  const ConvexPolyhedron cube = makeBox(Vec3::Zero(), Vec3::Constant(l));
  EXPECT_NEAR(spheroVolume(cube, r),
              l * l * l + 6 * l * l * r + 3 * kPi * l * r * r + 4.0 / 3.0 * kPi * r * r * r, 1e-14);
  const double a = 0.5, b = 1.5, c = 2.0;
  const ConvexPolyhedron box = makeBox(Vec3(1, 1, 1), Vec3(1 + a, 1 + b, 1 + c));
  EXPECT_NEAR(
      spheroVolume(box, r),
      a * b * c + 2 * (a * b + b * c + a * c) * r + kPi * (a + b + c) * r * r + 4.0 / 3.0 * kPi * r * r * r,
      1e-14);
}

TEST(PolyhedronOps, MinWidthIsThinnestExtent) {
  EXPECT_NEAR(minWidth(makeBox(Vec3::Zero(), Vec3(1.0, 0.2, 3.0))), 0.2, 1e-15);
  // Corner tetrahedron: the thinnest face-normal extent is from the slanted face to the origin, 1/sqrt(3).
  EXPECT_NEAR(minWidth(cornerTetrahedron(1, 1, 1, Vec3::Zero())), 1.0 / std::sqrt(3.0), 1e-15);
}

TEST(PolyhedronOps, ToBodyFrameOfRotatedBoxRecoversPrincipalAxes) {
  const Quat q = Quat(Eigen::AngleAxisd(0.7, Vec3(1.0, -2.0, 0.5).normalized()));
  const Vec3 t(0.3, -1.2, 4.0);
  const ConvexPolyhedron box = transformed(makeBox(Vec3(-0.5, -1.0, -1.5), Vec3(0.5, 1.0, 1.5)), q, t);
  const auto core = erode(box, 0.1);
  ASSERT_TRUE(core);
  const BodyFrameGrain g = toBodyFrame(box, *core);
  const double v = 6.0;
  EXPECT_NEAR(g.volume, v, 1e-12);
  EXPECT_NEAR((g.position - t).norm(), 0.0, 1e-12);
  // Sides (1, 2, 3): moments V/12 (a^2 + b^2) ascending 5, 10, 13 about the box's z, y, x axes.
  EXPECT_NEAR((g.principal_inertia - v / 12.0 * Vec3(5, 10, 13)).norm(), 0.0, 1e-12);
  const Mat3 r = g.orientation.toRotationMatrix();
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(r.col(0).dot(q * Vec3::UnitZ())), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(r.col(1).dot(q * Vec3::UnitY())), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(r.col(2).dot(q * Vec3::UnitX())), 1.0, 1e-12);
  ASSERT_EQ(g.core_body.vertices.size(), core->vertices.size());
  for (std::size_t i = 0; i < core->vertices.size(); ++i) {
    EXPECT_NEAR((g.position + g.orientation * g.core_body.vertices[i] - core->vertices[i]).norm(), 0.0,
                1e-12);
  }
  // In the body frame the core is an axis-aligned box 2.8 x 1.8 x 0.8 centred on the origin.
  const MassProps body = massProperties(g.core_body);
  EXPECT_NEAR(body.centroid.norm(), 0.0, 1e-12);
  EXPECT_NEAR((body.inertia - Mat3(body.inertia.diagonal().asDiagonal())).norm(), 0.0, 1e-12);
  EXPECT_NEAR(g.core_body.vertices[0].cwiseAbs().x(), 1.4, 1e-12);
  EXPECT_NEAR(g.core_body.vertices[0].cwiseAbs().z(), 0.4, 1e-12);
}

}  // namespace
}  // namespace runout::engine
