// The rough floor (docs/engine.md 7.1): the lattice and its analytic lookup, closed forms on it (a sphere
// at rest in a hollow at the height of three touching spheres, the requested restitution on a lattice
// sphere's top, the energy budget), the fixed layer that never moves and costs no pair among its own
// spheres, the edge that fails loudly, and a small column that runs to rest on it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <set>
#include <vector>

#include "engine/contact/contact_law.h"
#include "engine/scene/column.h"
#include "engine/world/rough_floor.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"
#include "rough_floor_setup.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;  // grain and fixed-sphere diameter [m]
constexpr double kR = 0.5 * kD;
constexpr double kRho = 2650.0;
constexpr double kKn = 4000.0;

ContactMaterial material(double e, double mu, double mu_roll) {
  return rough_test::material(kKn, e, mu, mu_roll);
}

SolverParams roughParams(double m_grain, double extent_m, const ContactMaterial& floor_m,
                         double dt_factor = 0.02) {
  return rough_test::params(kKn, kR, m_grain, extent_m, floor_m, dt_factor);
}

TEST(RoughFloorLattice, SitesTouchTheirNeighboursAndTheLookupFindsThem) {
  const RoughFloorDef def{kR, 10.0 * kD};
  const RoughFloorLattice lat(def);
  const std::vector<Vec3>& s = lat.sites();
  ASSERT_EQ(static_cast<std::int64_t>(s.size()), RoughFloorLattice::siteCount(def));
  // A disc of radius 10 d of a triangular lattice of spacing d: pi 10^2 / (sqrt(3)/2) = 363 sites.
  EXPECT_NEAR(static_cast<double>(s.size()), kPi * 100.0 / (std::sqrt(3.0) / 2.0), 20.0);
  const double a = lat.spacing(), h = a * std::sqrt(3.0) / 2.0;
  EXPECT_EQ(a, kD);
  int found = 0;
  for (int j = -15; j <= 15; ++j) {
    for (int i = -15; i <= 15; ++i) {
      const double x = (i + ((j & 1) ? 0.5 : 0.0)) * a, y = j * h;
      const int k = lat.site(i, j);
      ASSERT_EQ(k >= 0, std::hypot(x, y) <= def.extent_m) << i << ", " << j;
      if (k < 0) continue;
      ++found;
      EXPECT_EQ(s[k], Vec3(x, y, -kR));  // tops at z = 0
      // Touching neighbours in the row and in both rows next to it (the hexagonal close packing).
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{(j & 1) ? 1 : -1, 1}}) {
        const int n = lat.site(i + di, j + dj);
        if (n >= 0) {
          EXPECT_NEAR((s[n] - s[k]).norm(), kD, 1e-15) << i << ", " << j;
        }
      }
    }
  }
  EXPECT_EQ(found, static_cast<int>(s.size()));
  // forEachNear visits every site within reach (a superset), in site order, at most 3 x 3 of them.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-8.0 * kD, 8.0 * kD);
  for (int t = 0; t < 2000; ++t) {
    const Vec3 p(u(rng), u(rng), 0.5 * std::abs(u(rng)) / 8.0);
    const double reach = (t % 2 ? 1.0 : 0.75) * kD + kR * (t % 3) / 4.0;
    std::vector<int> seen;
    lat.forEachNear(p, reach, [&](int k) { seen.push_back(k); });
    EXPECT_LE(seen.size(), reach <= a ? 9u : 16u);
    for (std::size_t q = 1; q < seen.size(); ++q) EXPECT_LT(seen[q - 1], seen[q]);
    const std::set<int> visited(seen.begin(), seen.end());
    for (int k = 0; k < static_cast<int>(s.size()); ++k)
      if ((s[k] - p).norm() < reach) {
        EXPECT_TRUE(visited.count(k)) << "site " << k << " missed at trial " << t;
      }
  }
}

// The centre height of a sphere of radius r resting on three touching spheres of radius r whose centres
// are at z = -r, with normal stiffness k_n under its weight m g: each contact carries F = k_n delta along
// the line of centres, 3 F cos(theta) = m g, cos(theta) = (z + r) / (2 r - delta), and the centre is
// sqrt((2 r - delta)^2 - rho^2) above the centres' plane, rho = 2 r / sqrt(3) (the hollow's in-plane
// distance to each centre). Without load: z = r (2 sqrt(2/3) - 1) = 0.633 r.
double hollowRestHeight(double r, double m, double k_n) {
  const double rho = 2.0 * r / std::sqrt(3.0);
  double delta = 0.0;
  for (int it = 0; it < 100; ++it) {  // fixed point; converges at once (delta << r)
    const double dist = 2.0 * r - delta;
    const double cos_t = std::sqrt(dist * dist - rho * rho) / dist;
    delta = m * kGravity / (3.0 * cos_t * k_n);
  }
  const double dist = 2.0 * r - delta;
  return std::sqrt(dist * dist - rho * rho) - r;
}

TEST(RoughFloor, SphereInAHollowStaysAtRestAtTheHeightOfThreeTouchingSpheres) {
  World w;
  w.shape = GrainShape::kSphere;
  // The hollow between sites (0, 0), (1, 0) of row 0 and (0, 1) of row 1: its centroid (a / 2, h / 3).
  const Vec3 hollow(0.5 * kD, kD * std::sqrt(3.0) / 6.0, 0.0);
  addSphereGrain(w, kR, kRho, hollow);
  const double m = w.mass[0];
  const double z_eq = hollowRestHeight(kR, m, kKn);
  const double delta = 2.0 * kR - std::hypot(2.0 * kR / std::sqrt(3.0), z_eq + kR);
  w.x[0].z() = z_eq;
  std::printf("[measured] hollow: z_eq = %.12e m = %.9f r (unloaded 0.633 r = %.9f r), delta %.3e m\n", z_eq,
              z_eq / kR, 2.0 * std::sqrt(2.0 / 3.0) - 1.0, delta);
  EXPECT_NEAR(z_eq / kR, 2.0 * std::sqrt(2.0 / 3.0) - 1.0, 1e-4);
  // A large layer (50 d: about 9,000 fixed spheres) to show that its size costs nothing.
  Solver solver(w, roughParams(m, 50.0 * kD, material(0.1, 0.4, 0.1)));
  const std::int64_t n_fixed = solver.stats().fixed_grains;
  EXPECT_GT(n_fixed, 8000);
  double z_dev = 0.0, v_max = 0.0;
  while (solver.time() < 0.1) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    z_dev = std::max(z_dev, std::abs(w.x[0].z() - z_eq));
    v_max = std::max(v_max, w.v[0].norm());
  }
  const SolverStats& st = solver.stats();
  std::printf(
      "[measured] hollow: max |z - z_eq| = %.3e m (%.3e delta), max |v| = %.3e m/s, %.2f site "
      "evaluations per step, %lld fixed spheres\n",
      z_dev, z_dev / delta, v_max, static_cast<double>(st.floor_site_evals) / st.steps,
      static_cast<long long>(n_fixed));
  EXPECT_LT(z_dev, 1e-3 * delta);
  EXPECT_LT(v_max, 1e-9);
  EXPECT_LT(std::hypot(w.x[0].x() - hollow.x(), w.x[0].y() - hollow.y()), 1e-12);
  // The cost: the few lattice spheres under the grain (the lookup's 3 x 3 box at most), never a pair of
  // fixed spheres (there are 3 n_fixed touching ones) and nothing in the broad phase.
  EXPECT_EQ(st.grain_pairs, 0);
  EXPECT_GE(st.floor_site_evals, 3 * st.steps);
  EXPECT_LE(st.floor_site_evals, 9 * st.steps);
  // Dropped from 0.1 r above, it comes back to the same height: exactly without friction; with friction
  // the tangential springs keep some of the impact's load after it stopped (a static pre-stress, measured
  // 0.18 delta), within half the compression.
  for (const double mu : {0.0, 0.4}) {
    World w2;
    w2.shape = GrainShape::kSphere;
    addSphereGrain(w2, kR, kRho, hollow + Vec3(0, 0, z_eq + 0.1 * kR));
    Solver drop(w2, roughParams(m, 5.0 * kD, material(0.1, mu, mu > 0.0 ? 0.1 : 0.0)));
    while (drop.time() < 0.2) ASSERT_TRUE(drop.step()) << drop.failure().message;
    const double dz = std::abs(w2.x[0].z() - z_eq);
    std::printf(
        "[measured] hollow, dropped from 0.1 r, mu %.1f: |z - z_eq| = %.3e m (%.3f delta), |v| = %.3e m/s\n",
        mu, dz, dz / delta, w2.v[0].norm());
    EXPECT_LT(dz, (mu > 0.0 ? 0.5 : 1e-2) * delta);
    EXPECT_LT(w2.v[0].norm(), 1e-9);
  }
}

// Dropped head-on onto the top of site (0, 0), gravity off: the fixed sphere is infinitely heavy and at
// rest, so the contact is the sphere-on-wall case of the law (m_eff = m) and rebounds with e within 2 %
// at every entry phase of a step (test_damping's rule).
TEST(RoughFloor, SphereDroppedOnALatticeTopReboundsWithTheRequestedRestitution) {
  constexpr double kV0 = 0.1;
  for (const double e : {0.1, 0.5, 0.9}) {
    for (int phase = 0; phase < 8; ++phase) {
      World w;
      w.shape = GrainShape::kSphere;
      addSphereGrain(w, kR, kRho, Vec3(0, 0, 0));
      const double m = w.mass[0];
      SolverParams p = roughParams(m, 5.0 * kD, material(e, 0.4, 0.1));
      p.gravity = Vec3::Zero();
      const double gap = (10.0 + (phase + 0.5) / 8.0) * kV0 * p.dt_s;
      w.x[0].z() = kR + gap;
      w.v[0] = Vec3(0, 0, -kV0);
      Solver solver(w, p);
      bool touched = false;
      int quiet = 0;
      for (int k = 0; k < 1000000 && quiet < 20; ++k) {
        ASSERT_TRUE(solver.step()) << solver.failure().message;
        const bool touching = w.x[0].z() < kR;
        touched = touched || touching;
        quiet = touched && !touching ? quiet + 1 : 0;
      }
      ASSERT_TRUE(touched);
      const double e_meas = w.v[0].z() / kV0;
      EXPECT_NEAR(e_meas, e, 0.02 * e) << "e = " << e << ", phase " << phase;
      EXPECT_EQ(w.v[0].x(), 0.0);  // head-on: the site is exactly under the centre
      EXPECT_EQ(w.v[0].y(), 0.0);
      if (phase == 0) std::printf("[measured] lattice top: e_set %.2f e_meas %.5f\n", e, e_meas);
    }
  }
}

// A sphere thrown at the layer with spin, friction and rolling resistance: slides, rolls, bounces
// between lattice spheres and comes to rest; kinetic + potential + elastic + dissipated stays constant.
TEST(RoughFloor, EnergyBudgetCloses) {
  World w;
  w.shape = GrainShape::kSphere;
  addSphereGrain(w, kR, kRho, Vec3(0.1 * kD, 0.2 * kD, 1.5 * kR));
  w.v[0] = Vec3(0.15, 0.05, -0.1);
  w.L[0] = w.inertia[0].x() * Vec3(50.0, -100.0, 200.0);
  const double m = w.mass[0];
  SolverParams p = roughParams(m, 20.0 * kD, material(0.5, 0.4, 0.1), 0.05);
  p.track_energy = true;
  Solver solver(w, p);
  solver.startEnergyAccount();
  const EnergyBudget b0 = solver.energyBudget();
  double worst = 0.0;
  while (solver.time() < 0.2) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    if (solver.stats().steps % 100 == 0)
      worst = std::max(worst, std::abs(solver.energyBudget().total() - b0.total()));
  }
  const EnergyBudget b1 = solver.energyBudget();
  std::printf(
      "[measured] rough budget: dissipated damping %.4e friction %.4e rolling %.4e J, max |drift| "
      "%.3e J = %.3e of dissipated, final ke %.3e J, %.2f site evaluations per step\n",
      b1.dissipated_damping, b1.dissipated_friction, b1.dissipated_rolling, worst, worst / b1.dissipated(),
      b1.kinetic(), static_cast<double>(solver.stats().floor_site_evals) / solver.stats().steps);
  EXPECT_GT(b1.dissipated_damping, 0.0);
  EXPECT_GT(b1.dissipated_friction, 0.0);
  EXPECT_GT(b1.dissipated_rolling, 0.0);
  EXPECT_GT(b1.dissipated(), 0.5 * b0.kinetic());  // it did come to rest on the layer
  EXPECT_LT(worst, 1e-3 * b1.dissipated());
}

ColumnDef smallColumn(FloorKind floor) {
  ColumnDef def;
  def.model = GrainShape::kSphere;
  def.sphere_build = SphereBuild::kLattice;
  def.d_m = kD;
  def.R_i_m = 2.5 * kD;
  def.H_i_m = 2.0 * def.R_i_m;
  def.polydispersity = 0.2;
  def.floor = floor;
  def.t_max_s = 3.0;
  return def;
}

// The fixed layer under a collapsing column: its spheres keep their positions bit for bit, the world and
// the broad phase hold only the free grains, and each step evaluates a few lattice spheres per grain
// (the layer holds about 3 touching pairs per sphere, none of them evaluated).
TEST(RoughFloor, FixedGrainsNeverMoveAndCostNoPairAmongThemselves) {
  ColumnScene scene = buildColumn(smallColumn(FloorKind::kRough));
  ASSERT_TRUE(scene.info.build_error.empty()) << scene.info.build_error;
  World& w = scene.world;
  const int n = w.size();
  ASSERT_GT(n, 20);
  Solver solver(w, scene.params);
  const std::vector<Vec3> before = solver.roughFloor().sites();
  ASSERT_EQ(static_cast<int>(before.size()), scene.info.n_fixed);
  ASSERT_GT(scene.info.n_fixed, 3 * n);
  for (int k = 0; k < 20000; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
  solver.removeTube();
  double z_min = 1e9;
  for (int k = 0; k < 60000; ++k) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    for (int i = 0; i < n; ++i) z_min = std::min(z_min, w.x[i].z() - w.radius[i]);
  }
  const std::vector<Vec3>& after = solver.roughFloor().sites();
  ASSERT_EQ(after.size(), before.size());
  EXPECT_EQ(std::memcmp(after.data(), before.data(), before.size() * sizeof(Vec3)), 0);
  const RoughFloorLattice fresh(scene.params.rough_floor);
  EXPECT_EQ(std::memcmp(fresh.sites().data(), before.data(), before.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(w.size(), n);
  const SolverStats& st = solver.stats();
  std::printf(
      "[measured] rough column: %d grains, %d fixed, %lld grain pairs listed, %.2f site evaluations "
      "per step (%.3f per grain), lowest grain bottom %.3e m\n",
      n, scene.info.n_fixed, static_cast<long long>(st.grain_pairs),
      static_cast<double>(st.floor_site_evals) / st.steps,
      static_cast<double>(st.floor_site_evals) / st.steps / n, z_min);
  EXPECT_LE(st.grain_pairs, static_cast<std::int64_t>(n) * (n - 1) / 2);
  EXPECT_GT(st.floor_site_evals, 0);
  EXPECT_LE(st.floor_site_evals, 9LL * n * st.steps);
  EXPECT_LT(st.floor_site_evals / st.steps, 3LL * scene.info.n_fixed);
  EXPECT_LT(z_min, 0.0);  // grains sit in the hollows, below the tops (else the layer did nothing)
}

TEST(RoughFloor, SameBitsOnAnyThreadCount) {
  std::vector<std::vector<Vec3>> x;
  for (const int threads : {1, 2}) {
    ColumnScene scene = buildColumn(smallColumn(FloorKind::kRough));
    scene.params.threads = threads;
    Solver solver(scene.world, scene.params);
    for (int k = 0; k < 3000; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
    solver.removeTube();
    for (int k = 0; k < 6000; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
    x.push_back(scene.world.x);
  }
  ASSERT_EQ(x[0].size(), x[1].size());
  EXPECT_EQ(std::memcmp(x[0].data(), x[1].data(), x[0].size() * sizeof(Vec3)), 0);
}

// A grain rolled off the layer's edge stops the run with its own kind, not a silent fall.
TEST(RoughFloor, AGrainReachingTheEdgeFailsLoudly) {
  World w;
  w.shape = GrainShape::kSphere;
  addSphereGrain(w, kR, kRho, Vec3(0.5 * kD, kD * std::sqrt(3.0) / 6.0, 0.64 * kR));
  w.v[0] = Vec3(0.3, 0.0, 0.0);
  Solver solver(w, roughParams(w.mass[0], 6.0 * kD, material(0.1, 0.4, 0.1), 0.05));
  while (solver.time() < 0.5 && solver.step()) {
  }
  ASSERT_TRUE(solver.failure().failed);
  EXPECT_EQ(solver.failure().kind, FailureKind::kLeftFloor) << solver.failure().message;
  EXPECT_STREQ(failureKindName(solver.failure().kind), "left_floor");
  EXPECT_NE(solver.failure().message.find("edge of the rough floor"), std::string::npos);
  EXPECT_GT(std::hypot(w.x[0].x(), w.x[0].y()), 6.0 * kD - 2.0 * kD - 1e-12);
}

// A small column (R_i/d = 2.5, alpha = 2, lattice build) collapses to rest on the rough floor and stays
// on the layer, beside the same column on the flat floor.
TEST(RoughFloor, SmallColumnRunsToRest) {
  double runout[2] = {0.0, 0.0};
  for (const FloorKind floor : {FloorKind::kFlat, FloorKind::kRough}) {
    const ColumnDef def = smallColumn(floor);
    const ColumnRun run = runColumn(def);
    ASSERT_EQ(run.status, RunStatus::kAtRest) << run.message;
    const World& w = run.scene.world;
    double r_max = 0.0;
    for (int i = 0; i < w.size(); ++i)
      r_max = std::max(r_max, std::hypot(w.x[i].x(), w.x[i].y()) + w.radius[i]);
    runout[floor == FloorKind::kRough] = (r_max - def.R_i_m) / def.R_i_m;
    std::printf(
        "[measured] small column, %s floor: %d grains, halt %.3f s, farthest edge %.3e m ((r - R_i) / "
        "R_i = %.3f), %lld steps, wall %.2f s, fixed %d out to %.3e m\n",
        floor == FloorKind::kRough ? "rough" : "flat", w.size(), run.halt_time_s, r_max,
        runout[floor == FloorKind::kRough], static_cast<long long>(run.steps), run.wall_s,
        run.scene.info.n_fixed, run.scene.info.floor_extent_m);
    if (floor == FloorKind::kRough) {
      EXPECT_LT(r_max + kR, run.scene.info.floor_extent_m);
      EXPECT_GT(run.scene.info.n_fixed, 0);
      EXPECT_GT(run.stats.floor_site_evals, 0);
    } else {
      EXPECT_EQ(run.scene.info.n_fixed, 0);
      EXPECT_EQ(run.stats.floor_site_evals, 0);
    }
  }
}

}  // namespace
}  // namespace runout::engine
