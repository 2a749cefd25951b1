// Coulomb friction against the floor (docs/engine.md 5): a grain on an incline sticks below tan(theta) = mu
// and slides with a = g (sin theta - mu cos theta) above; a Voronoi grain resting face-down on the floor
// stays at rest. The incline is the flat floor under tilted gravity g (sin theta, 0, -cos theta).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "engine/contact/contact_law.h"
#include "engine/shape/polyhedron_ops.h"
#include "engine/shape/voronoi_column.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;     // grain size [m]
constexpr double kRho = 2650.0;  // [kg/m^3]
constexpr double kKn = 4000.0;   // [N/m]
constexpr double kMu = 0.4;      // floor friction mu_w

ContactMaterial floorMaterial(double mu, double mu_roll) {
  ContactMaterial m;
  m.k_n = kKn;
  m.k_t = 0.5 * kKn;
  m.zeta = dampingRatioForRestitution(0.1);
  m.mu = mu;
  m.mu_roll = mu_roll;
  return m;
}

enum class Grain { kCube, kSphere };

// One grain just touching the floor at rest, gravity tilted by theta about y.
struct Incline {
  World w;
  SolverParams p;
};

Incline makeIncline(Grain g, double theta, double mu_roll, ContactModel model = ContactModel::kFeatureSum) {
  Incline s;
  s.p.contact_model = model;
  double m = 0.0;
  if (g == Grain::kCube) {
    s.w.shape = GrainShape::kSpheroPolyhedron;
    const double half = 0.5 * kD / 1.1;
    const Vec3 h = Vec3::Constant(half);
    const double r_s = 0.1 * half;
    Vec3 inertia;
    double vol = 0.0;
    boxMass(h, r_s, kRho, m, inertia, vol);
    addPolyGrain(s.w, boxCore(h), r_s, m, inertia, Vec3(0, 0, half + r_s), Quat::Identity(), vol);
  } else {
    s.w.shape = GrainShape::kSphere;
    addSphereGrain(s.w, 0.5 * kD, kRho, Vec3(0, 0, 0.5 * kD));
    m = s.w.mass[0];
  }
  s.p.dt_s = 0.05 * std::sqrt(m / kKn);
  s.p.gravity = kGravity * Vec3(std::sin(theta), 0.0, -std::cos(theta));
  s.p.grain_floor = floorMaterial(kMu, mu_roll);
  s.p.grain_grain = s.p.grain_floor;
  s.p.grain_tube = s.p.grain_floor;
  return s;
}

const char* grainName(Grain g) { return g == Grain::kCube ? "cube" : "sphere"; }

// Below tan(theta) = mu the grain sticks: after settling 0.05 s it moves less than 1e-3 d in 0.2 s.
void expectSticks(Grain g, double mu_roll, ContactModel model = ContactModel::kFeatureSum) {
  const double theta = std::atan(0.75 * kMu);  // tan(theta) = 0.3
  Incline s = makeIncline(g, theta, mu_roll, model);
  Solver solver(s.w, s.p);
  const auto settle = static_cast<int>(std::ceil(0.05 / s.p.dt_s));
  const auto hold = static_cast<int>(std::ceil(0.2 / s.p.dt_s));
  for (int k = 0; k < settle; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
  const Vec3 x0 = s.w.x[0];
  const Quat q0 = s.w.q[0];
  double max_disp = 0.0;
  for (int k = 0; k < hold; ++k) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    max_disp = std::max(max_disp, (s.w.x[0] - x0).norm());
  }
  const double rot = q0.angularDistance(s.w.q[0]);
  std::printf(
      "[measured] %s (%s) on incline tan(theta) = %.3f < mu = %.2f (mu_roll %.2f): max displacement over "
      "0.2 s = %.3e d, final |omega| = %.3e 1/s, rotation %.3e rad\n",
      grainName(g), contactModelName(model), std::tan(theta), kMu, mu_roll, max_disp / kD,
      s.w.omega[0].norm(), rot);
  EXPECT_LT(max_disp, 1e-3 * kD);
  // The sphere's orientation is not integrated (kept at identity): its rolling shows as displacement.
  if (g == Grain::kCube) {
    EXPECT_LT(rot, 1e-3);
  }
}

// Above tan(theta) = mu the grain slides: fit x(t) = x0 + v0 t + a t^2 / 2 over [0.02, 0.1] s.
void expectSlides(Grain g, double mu_roll, double* a_out, ContactModel model = ContactModel::kFeatureSum) {
  const double theta = std::atan(1.5 * kMu);  // tan(theta) = 0.6
  Incline s = makeIncline(g, theta, mu_roll, model);
  Solver solver(s.w, s.p);
  std::vector<double> ts, xs;
  const double t0 = 0.02, t1 = 0.1;
  while (solver.time() < t1) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    if (solver.time() >= t0) {
      ts.push_back(solver.time() - t0);
      xs.push_back(s.w.x[0].x());
    }
  }
  // Least squares on (1, t, t^2 / 2).
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < ts.size(); ++k) {
    const Eigen::Vector3d row(1.0, ts[k], 0.5 * ts[k] * ts[k]);
    ata += row * row.transpose();
    atb += row * xs[k];
  }
  const Eigen::Vector3d c = ata.ldlt().solve(atb);
  const double a_fit = c[2];
  const double a_exact = kGravity * (std::sin(theta) - kMu * std::cos(theta));
  std::printf(
      "[measured] %s (%s) on incline tan(theta) = %.3f > mu = %.2f (mu_roll %.2f): a_fit = %.6f m/s^2, "
      "g (sin - mu cos) = %.6f m/s^2, rel err %+.4f %%, |omega| = %.3e 1/s, drift y = %.2e m, "
      "z = %.6e m\n",
      grainName(g), contactModelName(model), std::tan(theta), kMu, mu_roll, a_fit, a_exact,
      100.0 * (a_fit - a_exact) / a_exact, s.w.omega[0].norm(), s.w.x[0].y(), s.w.x[0].z());
  EXPECT_NEAR(a_fit, a_exact, 0.02 * a_exact);
  EXPECT_NEAR(s.w.x[0].y(), 0.0, 1e-12);
  if (a_out) *a_out = a_fit;
}

TEST(Incline, CubeSticksBelowFrictionAngle) { expectSticks(Grain::kCube, 0.0); }

TEST(Incline, CubeSlidesAboveFrictionAngle) { expectSlides(Grain::kCube, 0.0, nullptr); }

// The patch law: one tangential spring per grain and wall at the face patch's centroid, capped by mu times
// the patch's normal force, gives the same Coulomb limits.
TEST(Incline, PatchCubeSticksBelowFrictionAngle) { expectSticks(Grain::kCube, 0.0, ContactModel::kPatch); }

TEST(Incline, PatchCubeSlidesAboveFrictionAngle) {
  expectSlides(Grain::kCube, 0.0, nullptr, ContactModel::kPatch);
}

// A sphere rolls down any incline unless rolling resistance holds it: with the elastic-plastic rolling
// spring capped at mu_roll R F_n, it sticks when tan(theta) < mu and tan(theta) < mu_roll, and slides
// without rolling when mu_roll > mu (the friction torque mu R F_n cannot overcome the rolling cap).
TEST(Incline, SphereWithRollingResistanceSticksBelowFrictionAngle) { expectSticks(Grain::kSphere, 0.5); }

TEST(Incline, SphereWithRollingResistanceSlidesAboveFrictionAngle) {
  expectSlides(Grain::kSphere, 0.5, nullptr);
}

// The largest face of a convex core and its outward body-frame normal; false if the centre of mass does
// not project inside it with a margin (then the grain would tip over, not rest).
bool restingFace(const ConvexPolyhedron& core, Vec3& normal_out, double& margin_out) {
  double best_area = -1.0;
  bool ok = false;
  for (const auto& f : core.faces) {
    Vec3 an = Vec3::Zero();
    for (size_t k = 0; k < f.size(); ++k)
      an += core.vertices[f[k]].cross(core.vertices[f[(k + 1) % f.size()]]);
    const double area = 0.5 * an.norm();
    if (area <= best_area) continue;
    const Vec3 n = an.normalized();
    // Centre of mass (origin of the body frame) projected onto the face plane: inside every edge?
    const Vec3 p = n * n.dot(core.vertices[f[0]]);
    double margin = 1e300;
    for (size_t k = 0; k < f.size(); ++k) {
      const Vec3& a = core.vertices[f[k]];
      const Vec3& b = core.vertices[f[(k + 1) % f.size()]];
      const Vec3 inward = n.cross(b - a).normalized();
      margin = std::min(margin, inward.dot(p - a));
    }
    best_area = area;
    normal_out = n;
    margin_out = margin;
    ok = margin > 0.0;
  }
  return ok;
}

// A Voronoi grain (q = 0.5) resting on its largest face (mu_w = 0.4, e = 0.1, gravity): after settling
// 0.05 s it moves less than 1e-3 d and turns less than 1e-3 rad over the next second.
void expectVoronoiGrainStaysAtRest(ContactModel model) {
  VoronoiColumnDef vd;
  vd.d = kD;
  vd.radius = 2.0 * kD;
  vd.height = 2.0 * kD;
  vd.kept_fraction = 1.0;
  vd.regularity = 0.5;
  vd.sphero_radius = 0.05 * kD;
  vd.seed = 7;
  const VoronoiColumn col = generateVoronoiColumn(vd);
  ASSERT_FALSE(col.grains.empty());
  // The first grain that rests stably on its largest face (centre of mass projecting inside it by at
  // least 0.1 d).
  int chosen = -1;
  BodyFrameGrain b;
  Vec3 n_body = Vec3::UnitZ();
  double margin = 0.0;
  for (size_t i = 0; i < col.grains.size() && chosen < 0; ++i) {
    b = toBodyFrame(col.grains[i].cell, col.grains[i].core);
    if (restingFace(b.core_body, n_body, margin) && margin > 0.1 * kD) chosen = static_cast<int>(i);
  }
  ASSERT_GE(chosen, 0) << "no Voronoi grain of the test column rests stably on its largest face";

  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const double r_s = vd.sphero_radius;
  // Face normal turned to -z; the lowest core vertex placed at height r_s (just touching).
  const Quat q(Eigen::Quaterniond::FromTwoVectors(n_body, -Vec3::UnitZ()));
  double z_min = 1e300;
  for (const Vec3& v : b.core_body.vertices) z_min = std::min(z_min, (q * v).z());
  const double mass = b.volume * kRho;
  addPolyGrain(w, b.core_body, r_s, mass, b.principal_inertia * kRho, Vec3(0, 0, r_s - z_min), q, b.volume);
  SolverParams p;
  p.contact_model = model;
  p.dt_s = 0.05 * std::sqrt(mass / kKn);
  p.grain_floor = floorMaterial(0.4, 0.0);
  p.grain_grain = p.grain_floor;
  p.grain_tube = p.grain_floor;
  Solver solver(w, p);
  const auto settle = static_cast<int>(std::ceil(0.05 / p.dt_s));
  const auto hold = static_cast<int>(std::ceil(1.0 / p.dt_s));
  for (int k = 0; k < settle; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
  const Vec3 x0 = w.x[0];
  const Quat q0 = w.q[0];
  double max_disp = 0.0, max_rot = 0.0;
  for (int k = 0; k < hold; ++k) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    if ((k & 63) == 0 || k == hold - 1) {
      max_disp = std::max(max_disp, (w.x[0] - x0).norm());
      max_rot = std::max(max_rot, q0.angularDistance(w.q[0]));
    }
  }
  int face_verts = 0;
  for (const Vec3& v : b.core_body.vertices)
    if ((q * v).z() - z_min < 1e-9 * kD) ++face_verts;
  std::printf(
      "[measured] Voronoi grain %d, %s (%zu core vertices, %d on the resting face, COM margin %.3f d): "
      "max displacement over 1 s = %.3e d, max rotation = %.3e rad, final |v| = %.2e m/s\n",
      chosen, contactModelName(model), b.core_body.vertices.size(), face_verts, margin / kD, max_disp / kD,
      max_rot, w.v[0].norm());
  EXPECT_LT(max_disp, 1e-3 * kD);
  EXPECT_LT(max_rot, 1e-3);
}

TEST(Resting, VoronoiGrainFaceDownStaysAtRest) { expectVoronoiGrainStaysAtRest(ContactModel::kFeatureSum); }

// Under the patch law the resting face is one face-plane patch of four points whose moments about the
// centroid vanish at uniform overlap.
TEST(Resting, PatchVoronoiGrainFaceDownStaysAtRest) { expectVoronoiGrainStaysAtRest(ContactModel::kPatch); }

}  // namespace
}  // namespace runout::engine
