// Torque-free rotation of an asymmetric grain (docs/engine.md 8): the splitting integrator of Dullweber,
// Leimkuhler and McLachlan must conserve the world angular momentum and keep the rotational energy
// error bounded, through the flips of a rotation started near the unstable intermediate axis.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kRho = 2650.0;  // [kg/m^3]

// L = R diag(I) R^T omega, from the state the solver exposes (not from w.L).
Vec3 angularMomentum(const World& w, int i) {
  const Mat3 r = w.q[i].toRotationMatrix();
  return r * w.inertia[i].asDiagonal() * r.transpose() * w.omega[i];
}

double rotationalEnergy(const World& w, int i) { return 0.5 * w.omega[i].dot(angularMomentum(w, i)); }

// Euler's equations in the principal frame, I omega' = (I omega) x omega, by RK4 (the reference).
Vec3 eulerRhs(const Vec3& inertia, const Vec3& om) {
  return inertia.asDiagonal().inverse() * (inertia.cwiseProduct(om)).cross(om);
}

Vec3 eulerRk4(const Vec3& inertia, Vec3 om, double t, int n) {
  const double h = t / n;
  for (int k = 0; k < n; ++k) {
    const Vec3 k1 = eulerRhs(inertia, om);
    const Vec3 k2 = eulerRhs(inertia, om + 0.5 * h * k1);
    const Vec3 k3 = eulerRhs(inertia, om + 0.5 * h * k2);
    const Vec3 k4 = eulerRhs(inertia, om + h * k3);
    om += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return om;
}

struct Spinner {
  World w;
  SolverParams p;
  Vec3 omega_body0;
};

// Box core of half-extents (1, 0.6, 0.3) mm: I_x < I_y < I_z, y is the intermediate axis.
Spinner makeSpinner() {
  Spinner s;
  s.w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 h(1e-3, 0.6e-3, 0.3e-3);
  const double r_s = 5e-5;
  double m = 0.0, vol = 0.0;
  Vec3 inertia;
  boxMass(h, r_s, kRho, m, inertia, vol);
  const Quat q0(Eigen::AngleAxisd(0.9, Vec3(0.3, -1.0, 0.5).normalized()));
  addPolyGrain(s.w, boxCore(h), r_s, m, inertia, Vec3(0, 0, 1.0), q0, vol);
  // 100 1/s about the intermediate axis plus a 1 % perturbation about the other two, mostly along the
  // unstable direction of the linearised Euler equations (x and z of opposite signs).
  s.omega_body0 = Vec3(1.0, 100.0, -0.7);
  s.w.L[0] = q0 * inertia.cwiseProduct(s.omega_body0);
  s.p.dt_s = 1e-5;  // |omega| dt = 1e-3
  s.p.gravity = Vec3::Zero();
  s.p.floor = false;
  return s;
}

TEST(TorqueFreeRotation, IntermediateAxisConservesMomentumAndEnergy) {
  Spinner s = makeSpinner();
  World& w = s.w;
  Solver solver(w, s.p);
  ASSERT_LT(w.inertia[0].x(), w.inertia[0].y());
  ASSERT_LT(w.inertia[0].y(), w.inertia[0].z());
  const Vec3 l0 = angularMomentum(w, 0);
  const double e0 = rotationalEnergy(w, 0);
  double max_dl = 0.0, max_de = 0.0;
  int flips = 0;
  double last_sign = (w.q[0].conjugate() * l0).y() > 0.0 ? 1.0 : -1.0;
  for (int k = 1; k <= 100000; ++k) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    const Vec3 l = angularMomentum(w, 0);
    max_dl = std::max(max_dl, (l - l0).norm() / l0.norm());
    max_de = std::max(max_de, std::abs(rotationalEnergy(w, 0) - e0) / e0);
    const double ly_body = (w.q[0].conjugate() * l).y();
    if (ly_body * last_sign < 0.0) {
      ++flips;
      last_sign = -last_sign;
    }
  }
  std::printf(
      "[measured] torque-free box (1, 0.6, 0.3) mm, omega about the intermediate axis, 1e5 steps "
      "(|omega| dt = 1e-3): max |L - L0| / |L0| = %.3e, max |E - E0| / E0 = %.3e, %d flips\n",
      max_dl, max_de, flips);
  EXPECT_LT(max_dl, 1e-6);
  EXPECT_LT(max_de, 1e-4);
  // The rotation about the intermediate axis is unstable: it must flip (Dzhanibekov), else the test
  // did not exercise the tumbling it is about.
  EXPECT_GE(flips, 2);
  EXPECT_EQ(w.x[0], Vec3(0, 0, 1.0));
}

// Before the first flip, the body-frame angular velocity follows Euler's equations (RK4 reference with
// 100x smaller steps) to 1e-3 of |omega|.
TEST(TorqueFreeRotation, BodyAngularVelocityFollowsEulerEquations) {
  Spinner s = makeSpinner();
  World& w = s.w;
  Solver solver(w, s.p);
  const int n = 5000;  // 0.05 s
  for (int k = 0; k < n; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
  const Vec3 om_body = w.q[0].conjugate() * w.omega[0];
  const Vec3 ref = eulerRk4(w.inertia[0], s.omega_body0, n * s.p.dt_s, 100 * n);
  const double err = (om_body - ref).norm() / ref.norm();
  std::printf(
      "[measured] body omega after 0.05 s: (%.6f, %.6f, %.6f), Euler RK4 (%.6f, %.6f, %.6f), rel err "
      "%.3e\n",
      om_body.x(), om_body.y(), om_body.z(), ref.x(), ref.y(), ref.z(), err);
  // The perturbation must have grown, or the comparison says nothing about the dynamics.
  EXPECT_GT(std::abs(ref.x()), 5.0 * std::abs(s.omega_body0.x()));
  EXPECT_LT(err, 1e-3);
}

}  // namespace
}  // namespace runout::engine
