// The paper's MechSys conventions (engine/src/contact/law/mechsys.h, docs/engine.md 11.1), each pinned
// against its formula: the pair stiffness 2 k1 k2 / (k1 + k2); the full damping coefficient on every
// feature spring, so that a binary impact with s simultaneous springs rebounds with
// restitutionForDampingRatio(zeta_linear sqrt(s)) (a vertex on a face: s = 1, a cube face on the floor:
// s = 4, two aligned cube faces: s = 56); the projected tangential history, capped by the elastic normal
// force. Gravity is off in the impacts, so the velocities before and after are the free-flight ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "contact/law/law.h"
#include "contact/law/mechsys.h"
#include "engine/contact/contact_law.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;     // grain size [m]
constexpr double kRho = 2650.0;  // [kg/m^3]
constexpr double kKn = 4000.0;   // [N/m]
constexpr double kV0 = 0.1;      // approach speed [m/s]
constexpr double kE = 0.1;       // the restitution asked for

ContactMaterial mechsysMaterial() {
  ContactMaterial m;
  m.k_n = kKn;
  m.k_t = 0.5 * kKn;
  m.zeta = linearDampingRatio(kE);
  m.mu = 0.0;
  m.conventions = LawConventions::kMechsys;
  return m;
}

TEST(Mechsys, PairStiffnessIsTwiceTheReducedValue) {
  EXPECT_DOUBLE_EQ(law::mechsysPairStiffness(3e3, 6e3), 2.0 * 3e3 * 6e3 / (3e3 + 6e3));
  EXPECT_DOUBLE_EQ(law::mechsysPairStiffness(kKn, kKn), kKn);  // equal particles: the particle value
  EXPECT_EQ(law::mechsysPairStiffness(kKn, 0.0), 0.0);
}

TEST(Mechsys, EverySpringGetsTheFullDampingCoefficient) {
  const ContactMaterial m = mechsysMaterial();
  ContactMaterial r = m;
  r.conventions = LawConventions::kRunout;
  const double m_eff = 1e-5;
  for (int s : {1, 2, 4, 56}) {
    EXPECT_DOUBLE_EQ(law::ContactLaw::dampingCoefficient(m, m_eff, s), 2.0 * m.zeta * std::sqrt(kKn * m_eff));
    // the runout law shares it out, 1/sqrt(s) each
    EXPECT_NEAR(
        law::ContactLaw::dampingCoefficient(m, m_eff, s) / law::ContactLaw::dampingCoefficient(r, m_eff, s),
        std::sqrt(static_cast<double>(s)), 1e-12);
  }
}

TEST(Mechsys, TangentialHistoryIsProjectedAndCappedByTheElasticForce) {
  ContactMaterial m = mechsysMaterial();
  m.mu = 0.5;
  law::ContactGeom g;
  const double theta = 0.3;  // the contact normal turned by theta since xi was stored
  g.n = Vec3(std::sin(theta), 0.0, std::cos(theta));
  g.overlap = 1e-5;
  g.point = Vec3::Zero();
  const Vec3 xi0(1e-7, 0.0, 0.0);
  // No tangential motion: MechSys projects, the stored displacement shrinks by cos(theta).
  Vec3 xi = xi0;
  const law::LawForce f = law::ContactLaw::force(m, g, Vec3::Zero(), 0.0, 1e-6, false, xi);
  EXPECT_NEAR(xi.norm(), xi0.norm() * std::cos(theta), 1e-12 * xi0.norm());
  EXPECT_NEAR(xi.dot(g.n), 0.0, 1e-20);
  EXPECT_NEAR((f.ft + m.k_t * xi).norm(), 0.0, 1e-15);
  // The runout law rotates it, keeping its length.
  ContactMaterial r = m;
  r.conventions = LawConventions::kRunout;
  Vec3 xr = xi0;
  (void)law::ContactLaw::force(r, g, Vec3::Zero(), 0.0, 1e-6, false, xr);
  EXPECT_NEAR(xr.norm(), xi0.norm(), 1e-12 * xi0.norm());
  // A large slip while approaching fast: the cap is mu k_n delta / k_t from the elastic force, though the
  // normal force with its dashpot is larger.
  Vec3 xs = Vec3::Zero();
  const double g_n = 1.0;  // [kg/s]
  const Vec3 vrel = -0.5 * g.n + Vec3(0.0, 1.0, 0.0);
  const law::LawForce s = law::ContactLaw::force(m, g, vrel, g_n, 1e-5, false, xs);
  EXPECT_GT(s.fn, s.fn_elastic);
  EXPECT_NEAR(xs.norm(), m.mu * kKn * g.overlap / m.k_t, 1e-12 * xs.norm());
  EXPECT_NEAR(s.ft.norm(), m.mu * s.fn_elastic, 1e-12 * s.ft.norm());
}

enum class Impact { kSphereFloor, kCornerOnFloor, kFaceOnFloor, kAlignedCubes };

const char* impactName(Impact c) {
  switch (c) {
    case Impact::kSphereFloor:
      return "sphere-floor";
    case Impact::kCornerOnFloor:
      return "vertex-face";
    case Impact::kFaceOnFloor:
      return "face-floor";
    case Impact::kAlignedCubes:
      return "face-face";
  }
  return "?";
}

struct Rebound {
  double e = 0.0;
  long long springs = 0;
};

// One head-on impact under the MechSys law at dt = dt_factor sqrt(m / k_n).
Rebound impact(Impact c, double dt_factor) {
  World w;
  double m = 0.0;
  const bool pair = c == Impact::kAlignedCubes;
  const double half = 0.5 * kD / 1.1;
  const Vec3 h = Vec3::Constant(half);
  const double r_s = 0.1 * half;
  double mass = 0.0, volume = 0.0;
  Vec3 inertia;
  boxMass(h, r_s, kRho, mass, inertia, volume);
  const double gap = 1e-5;
  if (c == Impact::kSphereFloor) {
    w.shape = GrainShape::kSphere;
    addSphereGrain(w, 0.5 * kD, kRho, Vec3(0, 0, 0.5 * kD + gap));
    m = w.mass[0];
  } else {
    w.shape = GrainShape::kSpheroPolyhedron;
    m = mass;
    if (c == Impact::kCornerOnFloor) {
      // Body diagonal vertical: one core vertex straight below the centre, the impulse through it.
      const Quat q = Quat::FromTwoVectors(Vec3(1, 1, 1), Vec3(0, 0, 1));
      addPolyGrain(w, boxCore(h), r_s, mass, inertia, Vec3(0, 0, half * std::sqrt(3.0) + r_s + gap), q,
                   volume);
    } else if (c == Impact::kFaceOnFloor) {
      addPolyGrain(w, boxCore(h), r_s, mass, inertia, Vec3(0, 0, half + r_s + gap), Quat::Identity(), volume);
    } else {
      addPolyGrain(w, boxCore(h), r_s, mass, inertia, Vec3(0, 0, 0.01), Quat::Identity(), volume);
      addPolyGrain(w, boxCore(h), r_s, mass, inertia, Vec3(2.0 * (half + r_s) + gap, 0, 0.01),
                   Quat::Identity(), volume);
    }
  }
  if (pair) {
    w.v[0] = Vec3(kV0, 0, 0);
    w.v[1] = Vec3(-kV0, 0, 0);
  } else {
    w.v[0] = Vec3(0, 0, -kV0);
  }
  SolverParams p;
  p.dt_s = dt_factor * std::sqrt(m / kKn);
  p.gravity = Vec3::Zero();
  p.floor = !pair;
  p.grain_grain = mechsysMaterial();
  p.grain_floor = mechsysMaterial();
  p.grain_tube = mechsysMaterial();
  Solver solver(w, p);
  Rebound r;
  bool touched = false;
  int quiet = 0;
  for (int k = 0; k < 4000000 && quiet < 20; ++k) {
    EXPECT_TRUE(solver.step()) << solver.failure().message;
    r.springs = std::max<long long>(r.springs, solver.stats().max_springs_per_pair);
    const bool in_contact = solver.elasticEnergy() > 0.0;
    touched |= in_contact;
    quiet = (touched && !in_contact) ? quiet + 1 : 0;
  }
  EXPECT_TRUE(touched);
  r.e = pair ? (w.v[1] - w.v[0]).x() / (2.0 * kV0) : w.v[0].z() / kV0;
  return r;
}

// Each impact rebounds with the restitution of one spring-dashpot of damping ratio zeta_linear sqrt(s),
// s the springs that touched (counted by the solver: walls count one per core vertex).
TEST(Mechsys, RestitutionWithSSpringsIsThatOfZetaLinearTimesSqrtS) {
  const double zeta = linearDampingRatio(kE);
  struct Case {
    Impact impact;
    long long springs;
    double dt_factor;
  };
  // The aligned pair oscillates sqrt(56 * 2 / 4) times faster than the face on the floor: its step is
  // scaled so both are resolved alike (tests/engine/contact/law/test_damping.cpp measures why).
  for (const Case& c : {Case{Impact::kSphereFloor, 1, 0.002}, Case{Impact::kCornerOnFloor, 1, 0.002},
                        Case{Impact::kFaceOnFloor, 4, 0.002},
                        Case{Impact::kAlignedCubes, 56, 0.002 * std::sqrt(4.0 / 112.0)}}) {
    Rebound r = impact(c.impact, c.dt_factor);
    // The solver counts the springs of grain pairs; a wall contact has one per core vertex touching it.
    if (c.impact == Impact::kAlignedCubes) {
      EXPECT_EQ(r.springs, c.springs);
    } else {
      r.springs = c.springs;
    }
    const double expected = restitutionForDampingRatio(zeta * std::sqrt(static_cast<double>(r.springs)));
    std::printf(
        "[measured] mechsys %-12s s = %2lld: e = %.5f, restitutionForDampingRatio(%.4f sqrt(s)) = %.5f "
        "(%+.2f %%)\n",
        impactName(c.impact), r.springs, r.e, zeta, expected, 100.0 * (r.e - expected) / expected);
    EXPECT_NEAR(r.e, expected, 0.02 * expected) << impactName(c.impact);
  }
}

}  // namespace
}  // namespace runout::engine
