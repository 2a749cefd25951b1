// Energy bookkeeping of the integrator (docs/engine.md 8): with e = 1 and mu = 0 the contact law is a sum of
// conservative springs, so kinetic + gravitational + elastic energy is conserved by velocity Verlet up
// to a bounded error; and free fall from rest is exact for a constant force.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "engine/contact/contact_law.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;     // grain size [m]
constexpr double kRho = 2650.0;  // [kg/m^3]
constexpr double kKn = 4000.0;   // [N/m]

// Deterministic uniform double in [-1, 1) (not std::uniform_real_distribution: implementation-defined).
double uniformPm1(std::mt19937_64& rng) { return 2.0 * static_cast<double>(rng() >> 11) * 0x1.0p-53 - 1.0; }

Vec3 randomUnitBall(std::mt19937_64& rng) {
  for (;;) {
    const Vec3 v(uniformPm1(rng), uniformPm1(rng), uniformPm1(rng));
    if (v.squaredNorm() <= 1.0) return v;
  }
}

Quat randomRotation(std::mt19937_64& rng) {
  for (;;) {
    const Eigen::Vector4d c(uniformPm1(rng), uniformPm1(rng), uniformPm1(rng), uniformPm1(rng));
    const double n = c.norm();
    if (n > 0.1 && n <= 1.0) return Quat(c[0] / n, c[1] / n, c[2] / n, c[3] / n);
  }
}

ContactMaterial elastic() {
  ContactMaterial m;
  m.k_n = kKn;
  m.k_t = 0.5 * kKn;
  m.zeta = 0.0;  // e = 1
  m.mu = 0.0;
  m.mu_roll = 0.0;
  return m;
}

constexpr int kGrains = 200;
constexpr double kTubeRadius = 4.0 * kD;
constexpr int kSteps = 100000;

// Lattice sites (spacing `s`) inside the tube, kept `clear` from its wall, bottom layer at z0.
std::vector<Vec3> latticeSites(double s, double clear, double z0, int n) {
  std::vector<Vec3> sites;
  const int m = static_cast<int>(kTubeRadius / s) + 1;
  for (int k = 0; static_cast<int>(sites.size()) < n; ++k)
    for (int j = -m; j <= m && static_cast<int>(sites.size()) < n; ++j)
      for (int i = -m; i <= m && static_cast<int>(sites.size()) < n; ++i) {
        const Vec3 p(i * s, j * s, z0 + k * s);
        if (std::hypot(p.x(), p.y()) <= kTubeRadius - clear) sites.push_back(p);
      }
  return sites;
}

struct EnergyDrift {
  double e0 = 0.0;           ///< initial total energy [J]
  double ke0 = 0.0;          ///< initial kinetic energy [J]
  double max_dev = 0.0;      ///< max |E(t) - E0| [J]
  double final_dev = 0.0;    ///< E(end) - E0 [J]
  double max_elastic = 0.0;  ///< largest elastic energy seen [J]
  long long max_contacts = 0;
  long long rebuilds = 0;
};

double totalEnergy(const World& w, const Solver& s) {
  return kineticEnergy(w).total() + potentialEnergy(w) + s.elasticEnergy();
}

EnergyDrift runContainer(World& w, double dt) {
  SolverParams p;
  p.dt_s = dt;
  p.tube_radius_m = kTubeRadius;
  p.grain_grain = elastic();
  p.grain_floor = elastic();
  p.grain_tube = elastic();
  Solver solver(w, p);
  EnergyDrift d;
  d.e0 = totalEnergy(w, solver);
  d.ke0 = kineticEnergy(w).total();
  for (int k = 1; k <= kSteps; ++k) {
    EXPECT_TRUE(solver.step()) << solver.failure().message;
    if (solver.failure().failed) break;
    d.max_contacts = std::max<long long>(d.max_contacts, solver.stats().active_contacts);
    if (k % 100 == 0 || k == kSteps) {
      const double el = solver.elasticEnergy();
      const double e = kineticEnergy(w).total() + potentialEnergy(w) + el;
      d.max_dev = std::max(d.max_dev, std::abs(e - d.e0));
      d.max_elastic = std::max(d.max_elastic, el);
      d.final_dev = e - d.e0;
    }
  }
  d.rebuilds = solver.stats().rebuilds;
  return d;
}

void report(const char* what, const EnergyDrift& d) {
  std::printf(
      "[measured] %s: E0 = %.6e J (KE0 %.3e J), max |E - E0| / E0 = %.3e (/ KE0 = %.3e), final "
      "(E - E0) / E0 = %+.3e, max elastic / E0 = %.2e, max active contacts %lld, rebuilds %lld\n",
      what, d.e0, d.ke0, d.max_dev / d.e0, d.max_dev / d.ke0, d.final_dev / d.e0, d.max_elastic / d.e0,
      d.max_contacts, d.rebuilds);
}

// 200 elastic frictionless spheres in the tube on the floor, gravity on, random initial velocities:
// KE + PE + elastic conserved to 0.5 % over 1e5 steps.
TEST(EnergyConservation, SpheresInContainer) {
  std::mt19937_64 rng(42);
  World w;
  w.shape = GrainShape::kSphere;
  const double r = 0.5 * kD;
  for (const Vec3& x : latticeSites(1.15 * kD, 0.6 * kD, 0.6 * kD, kGrains)) {
    const int i = addSphereGrain(w, r, kRho, x);
    w.v[i] = 0.2 * randomUnitBall(rng);
    w.L[i] = w.inertia[i].x() * 500.0 * randomUnitBall(rng);  // |omega| up to 500 1/s
  }
  ASSERT_EQ(w.size(), kGrains);
  const EnergyDrift d = runContainer(w, 0.05 * std::sqrt(w.mass[0] / kKn));
  report("spheres", d);
  // A colliding pack, not a dilute gas: the springs hold a visible share of the energy.
  EXPECT_GE(d.max_contacts, 10);
  EXPECT_GT(d.max_elastic, 1e-3 * d.e0);
  EXPECT_LT(d.max_dev, 5e-3 * d.e0);
}

// The same with sphero-boxes (core half-extents (0.8, 0.6, 0.45) mm, r_s = 0.1 mm) of random
// orientations.
TEST(EnergyConservation, SpheroBoxesInContainer) {
  std::mt19937_64 rng(43);
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 h(0.8e-3, 0.6e-3, 0.45e-3);
  const double r_s = 1e-4;
  double m = 0.0, vol = 0.0;
  Vec3 inertia;
  boxMass(h, r_s, kRho, m, inertia, vol);
  const double bound = h.norm() + r_s;
  for (const Vec3& x : latticeSites(2.05 * bound, 1.02 * bound, 1.02 * bound, kGrains)) {
    const int i = addPolyGrain(w, boxCore(h), r_s, m, inertia, x, randomRotation(rng), vol);
    w.v[i] = 0.2 * randomUnitBall(rng);
    w.L[i] = inertia.x() * 300.0 * randomUnitBall(rng);
  }
  ASSERT_EQ(w.size(), kGrains);
  const EnergyDrift d = runContainer(w, 0.05 * std::sqrt(m / kKn));
  report("sphero-boxes", d);
  EXPECT_GE(d.max_contacts, 10);
  EXPECT_GT(d.max_elastic, 1e-3 * d.e0);
  EXPECT_LT(d.max_dev, 5e-3 * d.e0);
}

// Free fall from rest: velocity Verlet is exact for a constant force, so after 1000 steps the drop is
// g t^2 / 2 to rounding (relative 1e-9), with no sideways drift and no spin.
void expectFreeFall(World& w) {
  SolverParams p;
  p.dt_s = 1e-4;
  p.floor = true;  // 1 m below: never reached
  Solver solver(w, p);
  const Vec3 x0 = w.x[0];
  const Quat q0 = w.q[0];
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
  const double t = 1000 * p.dt_s;
  const double drop = x0.z() - w.x[0].z();
  const double exact = 0.5 * kGravity * t * t;
  std::printf(
      "[measured] free fall (%s): drop %.15e m, g t^2 / 2 = %.15e m, rel err %.2e, v_z rel err %.2e\n",
      w.shape == GrainShape::kSphere ? "sphere" : "polyhedron", drop, exact, std::abs(drop - exact) / exact,
      std::abs(w.v[0].z() + kGravity * t) / (kGravity * t));
  EXPECT_NEAR(drop, exact, 1e-9 * exact);
  EXPECT_NEAR(w.v[0].z(), -kGravity * t, 1e-9 * kGravity * t);
  EXPECT_EQ(w.x[0].x(), x0.x());
  EXPECT_EQ(w.x[0].y(), x0.y());
  EXPECT_EQ(w.L[0].norm(), 0.0);
  EXPECT_LT(q0.angularDistance(w.q[0]), 1e-15);
}

TEST(FreeFall, SphereFromRest) {
  World w;
  w.shape = GrainShape::kSphere;
  addSphereGrain(w, 0.5 * kD, kRho, Vec3(1e-3, -2e-3, 1.0));
  expectFreeFall(w);
}

TEST(FreeFall, PolyhedronFromRest) {
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 h(1e-3, 0.6e-3, 0.3e-3);
  double m = 0.0, vol = 0.0;
  Vec3 inertia;
  boxMass(h, 1e-4, kRho, m, inertia, vol);
  addPolyGrain(w, boxCore(h), 1e-4, m, inertia, Vec3(1e-3, -2e-3, 1.0),
               Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())), vol);
  expectFreeFall(w);
}

}  // namespace
}  // namespace runout::engine
