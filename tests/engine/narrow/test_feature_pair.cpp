// Degenerate contact geometry of sphero-polyhedra (docs/engine.md 5, the pitfalls a test must cover): exactly
// parallel and aligned faces, exactly parallel edges. The forces must be finite and obey action-reaction,
// and a face-face contact must push along the face normal. One solver step with a tiny time step and
// zero velocities leaves the configuration unchanged, so w.force after step() is the contact force of the
// configuration as built (gravity off).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;              // outer grain size [m]
constexpr double kRho = 2650.0;           // [kg/m^3]
constexpr double kKn = 4000.0;            // [N/m]
constexpr double kHalf = 0.5 * kD / 1.1;  // core half-size: outer size d with r_s = 0.1 h
constexpr double kRs = 0.1 * kHalf;       // sphero-radius [m]

struct PairForces {
  Vec3 f0, f1, t0, t1;  // force and torque (about the centre) on grain 0 and grain 1
  Vec3 x0, x1;
  long long springs = 0;
};

// Two sphero-cubes at x0 and x1 (axis-aligned), one step with dt = 1e-12 s.
PairForces contactForces(const Vec3& x0, const Vec3& x1) {
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 h = Vec3::Constant(kHalf);
  double m = 0.0, vol = 0.0;
  Vec3 inertia;
  boxMass(h, kRs, kRho, m, inertia, vol);
  addPolyGrain(w, boxCore(h), kRs, m, inertia, x0, Quat::Identity(), vol);
  addPolyGrain(w, boxCore(h), kRs, m, inertia, x1, Quat::Identity(), vol);
  SolverParams p;
  p.dt_s = 1e-12;
  p.gravity = Vec3::Zero();
  p.floor = false;
  p.grain_grain.k_n = kKn;
  p.grain_grain.k_t = 0.5 * kKn;
  p.grain_grain.zeta = 0.0;  // no dashpot: the force is the spring force of the configuration
  p.grain_grain.mu = 0.4;
  Solver solver(w, p);
  EXPECT_TRUE(solver.step()) << solver.failure().message;
  PairForces r{
      w.force[0], w.force[1], w.torque[0], w.torque[1], w.x[0], w.x[1], solver.stats().max_springs_per_pair};
  return r;
}

void expectActionReaction(const PairForces& r, const char* what) {
  ASSERT_TRUE(r.f0.allFinite() && r.f1.allFinite() && r.t0.allFinite() && r.t1.allFinite()) << what;
  const double f = r.f1.norm();
  ASSERT_GT(f, 0.0) << what << ": no contact force";
  EXPECT_LT((r.f0 + r.f1).norm(), 1e-12 * f) << what;
  // Angular momentum about the origin: x0 x f0 + t0 + x1 x f1 + t1 = 0.
  const Vec3 lsum = r.x0.cross(r.f0) + r.t0 + r.x1.cross(r.f1) + r.t1;
  EXPECT_LT(lsum.norm(), 1e-12 * f * kD) << what;
}

void print(const char* what, const PairForces& r, double overlap) {
  std::printf(
      "[measured] %s: %lld springs, F1 = (%.6e, %.6e, %.6e) N, |F0 + F1| / |F| = %.1e, |F| / "
      "(springs k_n delta) = %.12f, |T0| = %.2e N m, |T1| = %.2e N m\n",
      what, r.springs, r.f1.x(), r.f1.y(), r.f1.z(), (r.f0 + r.f1).norm() / r.f1.norm(),
      r.f1.norm() / (r.springs * kKn * overlap), r.t0.norm(), r.t1.norm());
}

// Exactly aligned faces (same square, same position), overlap 1 % of 2 r_s.
TEST(ContactGeometry, AlignedParallelFacesPushAlongTheNormal) {
  const double overlap = 0.01 * 2.0 * kRs;
  const PairForces r = contactForces(Vec3(0, 0, 0), Vec3(2.0 * (kHalf + kRs) - overlap, 0, 0));
  print("aligned face-face", r, overlap);
  expectActionReaction(r, "aligned face-face");
  const double f = r.f1.norm();
  EXPECT_GT(r.f1.x(), 0.0);
  EXPECT_LT(r.f1.tail<2>().norm(), 1e-12 * f) << "face-face force leaves the face normal";
  // Every touching feature pair has the same overlap, so the force is springs * k_n * delta.
  EXPECT_NEAR(f, r.springs * kKn * overlap, 1e-9 * f);
  // Symmetric configuration: no torque about either centre.
  EXPECT_LT(r.t0.norm(), 1e-12 * f * kD);
  EXPECT_LT(r.t1.norm(), 1e-12 * f * kD);
}

// Parallel faces, the second square shifted in its plane by (0.3, 0.2) h: still along the normal.
TEST(ContactGeometry, OffsetParallelFacesPushAlongTheNormal) {
  const double overlap = 0.01 * 2.0 * kRs;
  const PairForces r =
      contactForces(Vec3(0, 0, 0), Vec3(2.0 * (kHalf + kRs) - overlap, 0.3 * kHalf, 0.2 * kHalf));
  print("offset face-face", r, overlap);
  expectActionReaction(r, "offset face-face");
  const double f = r.f1.norm();
  EXPECT_GT(r.f1.x(), 0.0);
  EXPECT_LT(r.f1.tail<2>().norm(), 1e-12 * f) << "face-face force leaves the face normal";
  EXPECT_NEAR(f, r.springs * kKn * overlap, 1e-9 * f);
}

// Two cubes corner to corner across the xy diagonal: their vertical edges at the near corners are
// exactly parallel and coincide in extent. The force must be along the diagonal by symmetry.
TEST(ContactGeometry, ParallelEdgesEdgeToEdge) {
  const double overlap = 0.01 * 2.0 * kRs;
  const double c = 2.0 * kHalf + (2.0 * kRs - overlap) / std::sqrt(2.0);  // edge distance 2 r_s - overlap
  const PairForces r = contactForces(Vec3(0, 0, 0), Vec3(c, c, 0));
  print("parallel edges", r, overlap);
  expectActionReaction(r, "parallel edges");
  const double f = r.f1.norm();
  const Vec3 diag = Vec3(1, 1, 0).normalized();
  EXPECT_GT(r.f1.dot(diag), 0.0);
  EXPECT_LT((r.f1 - r.f1.dot(diag) * diag).norm(), 1e-12 * f) << "edge-edge force leaves the diagonal";
  EXPECT_NEAR(f, r.springs * kKn * overlap, 1e-9 * f);
  EXPECT_LT(r.t0.norm(), 1e-12 * f * kD);
}

// The same parallel edges overlapping over half their length (second cube shifted by h along z).
TEST(ContactGeometry, ParallelEdgesPartlyOverlapping) {
  const double overlap = 0.01 * 2.0 * kRs;
  const double c = 2.0 * kHalf + (2.0 * kRs - overlap) / std::sqrt(2.0);
  const PairForces r = contactForces(Vec3(0, 0, 0), Vec3(c, c, kHalf));
  print("parallel edges, half overlap", r, overlap);
  expectActionReaction(r, "parallel edges, half overlap");
  const double f = r.f1.norm();
  const Vec3 diag = Vec3(1, 1, 0).normalized();
  EXPECT_GT(r.f1.dot(diag), 0.0);
  EXPECT_LT((r.f1 - r.f1.dot(diag) * diag).norm(), 1e-12 * f) << "edge-edge force leaves the diagonal";
}

// The force is a continuous function of the configuration (the feature distances are): a lateral shift
// of 1e-6 r_s from exact alignment changes it by less than 1e-4. The scan also records how the number of
// touching feature pairs, and with it the contact stiffness, falls as the faces move out of alignment.
TEST(ContactGeometry, FaceContactForceIsContinuousInLateralOffset) {
  const double overlap = 0.01 * 2.0 * kRs;
  const double x1 = 2.0 * (kHalf + kRs) - overlap;
  const PairForces aligned = contactForces(Vec3(0, 0, 0), Vec3(x1, 0, 0));
  const PairForces tiny = contactForces(Vec3(0, 0, 0), Vec3(x1, 1e-6 * kRs, 0));
  const double rel = (tiny.f1 - aligned.f1).norm() / aligned.f1.norm();
  std::printf(
      "[measured] face-face force vs lateral offset s (overlap 1 %% of 2 r_s): s = 1e-6 r_s changes F "
      "by %.2e relative\n",
      rel);
  for (const double s : {0.0, 1e-6, 0.01, 0.1, 0.2, 0.3, 0.5, 1.0, 3.0}) {
    const PairForces r = contactForces(Vec3(0, 0, 0), Vec3(x1, s * kRs, 0));
    std::printf("[measured]   s = %-6g r_s: %2lld springs, F_x = %.6e N = %.3f x (4 k_n delta)\n", s,
                r.springs, r.f1.x(), r.f1.x() / (4.0 * kKn * overlap));
  }
  EXPECT_LT(rel, 1e-4);
}

}  // namespace
}  // namespace runout::engine
