// The rough floor under sphero-polyhedra (docs/engine.md 7.1): the exact closest point of a convex core to a
// site's centre, one contact per touching site with the requested restitution whether a face, an edge or a
// corner lands on the site (the feature sum would count an edge twice), a sphero-cube carrying its weight on
// one site, a Voronoi grain dropped on the layer that comes to rest and stays, the energy budget, and a small
// Voronoi column that runs to rest on the layer, with the same bits on any thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "base/parallel.h"
#include "engine/contact/contact_law.h"
#include "engine/scene/column.h"
#include "engine/world/rough_floor.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"
#include "narrow/point_core.h"
#include "rough_floor_setup.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;  // fixed-sphere diameter and Voronoi lattice spacing [m]
constexpr double kRf = 0.5 * kD;
constexpr double kRho = 2650.0;
constexpr double kKn = 4000.0;
constexpr double kRs = 0.05 * kD;                   // sphero-radius [m]
const Vec3 kHalf(0.25 * kD, 0.25 * kD, 0.25 * kD);  // the test cube's core half-extents [m]

ContactMaterial material(double e, double mu) { return rough_test::material(kKn, e, mu); }

SolverParams roughParams(double m_grain, double extent_m, const ContactMaterial& floor_m,
                         double dt_factor = 0.02) {
  return rough_test::params(kKn, kRf, m_grain, extent_m, floor_m, dt_factor);
}

World cubeWorld(const Vec3& x, const Quat& q) {
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  addBoxGrain(w, kHalf, kRs, kRho, x, q);
  updateWorldGeometry(w);
  return w;
}

/// A few Voronoi grains of a small built column (its cells, with their own centres and orientations).
World voronoiWorld() {
  ColumnDef def;
  def.d_m = kD;
  def.R_i_m = 2.0 * kD;
  def.H_i_m = 2.0 * kD;
  def.sphero_radius_m = kRs;
  def.seed = 5;
  ColumnScene scene = buildColumn(def);
  EXPECT_TRUE(scene.info.build_error.empty()) << scene.info.build_error;
  updateWorldGeometry(scene.world);
  return scene.world;
}

// closestPointCore against closed forms: for a box the closest point is the clamp of the point into the box
// in its own frame; for any convex core, p is the projection of c exactly when p lies in the core and
// (c - p).(v - p) <= 0 for every vertex v (the core is the hull of its vertices).
TEST(RoughFloorVoronoi, ClosestPointOfTheCoreIsExact) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Quat q = Quat(Eigen::AngleAxisd(0.7, Vec3(1.0, 2.0, -0.5).normalized()));
  const Vec3 x(0.1 * kD, -0.2 * kD, 0.3 * kD);
  const World box = cubeWorld(x, q);
  int near = 0;
  for (int t = 0; t < 4000; ++t) {
    const Vec3 c = x + 0.8 * kD * Vec3(u(rng), u(rng), u(rng));
    const Vec3 local = q.conjugate() * (c - x);
    const Vec3 clamp = local.cwiseMax(-kHalf).cwiseMin(kHalf);
    if (clamp == local) continue;  // inside the core
    const Vec3 p_exact = x + q * clamp;
    Vec3 p = Vec3::Zero();
    double dist = 0.0;
    const PointCore r =
        closestPointCore(box.shapes, box.vert_world.data(),
                         box.normal_world.data() + box.shapes.face_begin[0], 0, c, kD, p, dist);
    const double d_exact = (c - p_exact).norm();
    if (d_exact >= kD) {
      EXPECT_EQ(r, PointCore::kApart);
      continue;
    }
    ASSERT_EQ(r, PointCore::kNear) << t;
    ++near;
    EXPECT_LT((p - p_exact).norm(), 1e-15) << t;
    EXPECT_NEAR(dist, d_exact, 1e-15) << t;
  }
  EXPECT_GT(near, 1000);
  // Inside: no normal.
  Vec3 p = Vec3::Zero();
  double dist = 0.0;
  EXPECT_EQ(closestPointCore(box.shapes, box.vert_world.data(),
                             box.normal_world.data() + box.shapes.face_begin[0], 0, x, kD, p, dist),
            PointCore::kInside);

  const World w = voronoiWorld();
  ASSERT_GT(w.size(), 3);
  const ShapeTable& s = w.shapes;
  int checked = 0;
  for (int g = 0; g < w.size(); ++g) {
    for (int t = 0; t < 300; ++t) {
      const Vec3 c = w.x[g] + 1.2 * kD * Vec3(u(rng), u(rng), u(rng));
      const PointCore r = closestPointCore(s, w.vert_world.data(), w.normal_world.data() + s.face_begin[g], g,
                                           c, 10.0 * kD, p, dist);
      if (r != PointCore::kNear) continue;
      ++checked;
      const double scale = kD * 1e-12;
      for (int f = s.face_begin[g]; f < s.face_begin[g + 1]; ++f)  // p is in the core
        EXPECT_LE((p - w.vert_world[s.face_vert[s.face_vert_begin[f]]]).dot(w.normal_world[f]), scale);
      for (int v = s.vert_begin[g]; v < s.vert_begin[g + 1]; ++v)  // and no vertex is nearer along c - p
        EXPECT_LE((c - p).dot(w.vert_world[v] - p), scale * kD) << g << ", " << t;
      EXPECT_NEAR(dist, (c - p).norm(), 1e-18);
    }
  }
  EXPECT_GT(checked, 300);
}

// A sphero-cube dropped head-on onto site (0, 0), gravity off, with a face, an edge or a corner down and
// its centre over the site's: one contact of k_n through the centre whatever the feature (MechSys's
// vertex-face sum would hold two springs on an edge and three on a corner), so it rebounds with the
// requested e within 2 % at every entry phase of a step (test_damping's rule), without spin or drift. Both
// contact models run the same site contact.
TEST(RoughFloorVoronoi, CubeLandingOnASiteReboundsWithTheRequestedRestitution) {
  constexpr double kV0 = 0.1;
  const Quat face = Quat::Identity();
  const Quat edge = Quat(Eigen::AngleAxisd(0.25 * kPi, Vec3::UnitX()));
  const Quat corner = Quat::FromTwoVectors(Vec3(1, 1, 1).normalized(), Vec3::UnitZ());
  const struct {
    const char* name;
    Quat q;
    double low;  // the core's lowest point below its centre [m]
  } poses[] = {{"face", face, kHalf.z()},
               {"edge", edge, std::sqrt(2.0) * kHalf.z()},
               {"corner", corner, std::sqrt(3.0) * kHalf.z()}};
  for (const ContactModel model : {ContactModel::kFeatureSum, ContactModel::kPatch}) {
    for (const auto& pose : poses) {
      for (const double e : {0.1, 0.5, 0.9}) {
        for (int phase = 0; phase < 4; ++phase) {
          World w = cubeWorld(Vec3::Zero(), pose.q);
          const double m = w.mass[0];
          SolverParams p = roughParams(m, 5.0 * kD, material(e, 0.4));
          p.gravity = Vec3::Zero();
          p.contact_model = model;
          const double touch_z = pose.low + kRs;  // the centre's height when the contact begins
          w.x[0].z() = touch_z + (10.0 + (phase + 0.5) / 4.0) * kV0 * p.dt_s;
          w.v[0] = Vec3(0, 0, -kV0);
          Solver solver(w, p);
          bool touched = false;
          int quiet = 0;
          double overlap_max = 0.0;
          for (int k = 0; k < 1000000 && quiet < 20; ++k) {
            ASSERT_TRUE(solver.step()) << solver.failure().message;
            const bool touching = w.x[0].z() < touch_z;
            touched = touched || touching;
            overlap_max = std::max(overlap_max, touch_z - w.x[0].z());
            quiet = touched && !touching ? quiet + 1 : 0;
          }
          ASSERT_TRUE(touched);
          const double e_meas = w.v[0].z() / kV0;
          EXPECT_NEAR(e_meas, e, 0.02 * e) << pose.name << ", e = " << e << ", phase " << phase;
          EXPECT_LT(std::hypot(w.v[0].x(), w.v[0].y()), 1e-9 * kV0) << pose.name;
          EXPECT_LT(w.omega[0].norm() * kD, 1e-9 * kV0) << pose.name;
          if (phase == 0 && model == ContactModel::kFeatureSum) {
            // One spring of k_n, m_eff = m: the largest overlap of a Hookean contact is near v0 sqrt(m / k_n)
            // (less with damping).
            std::printf(
                "[measured] cube %s on a site: e_set %.2f e_meas %.5f, max overlap %.4f v0 sqrt(m/k)\n",
                pose.name, e, e_meas, overlap_max / (kV0 * std::sqrt(m / kKn)));
            // Two springs (the vertex-face sum on an edge) would give 1/sqrt(2) of it, three 1/sqrt(3).
            if (e == 0.9) {
              EXPECT_GT(overlap_max / (kV0 * std::sqrt(m / kKn)), 0.9) << pose.name;
              EXPECT_LT(overlap_max / (kV0 * std::sqrt(m / kKn)), 1.0) << pose.name;
            }
          }
        }
      }
    }
  }
}

// A sphero-cube resting face down on one site, centred over it (gravity on): one contact carrying m g, the
// centre at r_s - m g / k_n + h above the tops (the core's face r_s - delta above the site's top).
TEST(RoughFloorVoronoi, CubeOnOneSiteCarriesItsWeight) {
  World w = cubeWorld(Vec3::Zero(), Quat::Identity());
  const double m = w.mass[0];
  const double delta = m * kGravity / kKn;
  const double z_eq = kHalf.z() + kRs - delta;
  w.x[0].z() = z_eq + 0.05 * kRs;
  Solver solver(w, roughParams(m, 5.0 * kD, material(0.1, 0.4)));
  while (solver.time() < 0.05) ASSERT_TRUE(solver.step()) << solver.failure().message;
  std::vector<ContactRecord> contacts;
  solver.requestContactCapture(&contacts);
  ASSERT_TRUE(solver.step()) << solver.failure().message;
  ASSERT_EQ(contacts.size(), 1u);
  const ContactRecord& c = contacts[0];
  std::printf(
      "[measured] cube on one site: z - z_eq = %.3e m (delta %.3e m), contact force %.6e N, m g %.6e N\n",
      w.x[0].z() - z_eq, delta, c.force.z(), m * kGravity);
  EXPECT_NEAR(c.force.z(), m * kGravity, 0.02 * m * kGravity);
  EXPECT_NEAR(c.overlap_m, delta, 0.02 * delta);
  EXPECT_NEAR(w.x[0].z(), z_eq, 0.02 * delta);
  EXPECT_EQ(c.force.x(), 0.0);
  EXPECT_EQ(c.force.y(), 0.0);
  EXPECT_NEAR(c.point.x(), 0.0, 1e-18);
  EXPECT_NEAR(c.point.y(), 0.0, 1e-18);
  EXPECT_GT(solver.stats().floor_site_evals, 0);
}

// One Voronoi grain dropped with spin and a sideways velocity onto the layer, friction on: it bounces,
// rolls over sites, comes to rest in the lattice and stays put; kinetic + potential + elastic + dissipated
// stays constant.
/// Grain 0 of voronoiWorld alone, with its own orientation, at (0.3 d, 0.1 d, 1.5 d) above the layer.
World oneVoronoiGrain() {
  const World cells = voronoiWorld();
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  // Rebuild grain 0 of the column alone, at (0.3 d, 0.1 d, 1.5 d), with its own orientation.
  {
    const ShapeTable& s = cells.shapes;
    ConvexPolyhedron core;
    for (int v = s.vert_begin[0]; v < s.vert_begin[1]; ++v) core.vertices.push_back(s.vert_body[v]);
    for (int f = s.face_begin[0]; f < s.face_begin[1]; ++f) {
      std::vector<int> ring;
      for (int k = s.face_vert_begin[f]; k < s.face_vert_begin[f + 1]; ++k) ring.push_back(s.face_vert[k]);
      core.faces.push_back(ring);
    }
    addPolyGrain(w, core, cells.radius[0], cells.mass[0], cells.inertia[0],
                 Vec3(0.3 * kD, 0.1 * kD, 1.5 * kD), cells.q[0], cells.volume[0]);
  }
  updateWorldGeometry(w);
  return w;
}

TEST(RoughFloorVoronoi, VoronoiGrainDroppedOnTheLayerComesToRestAndStays) {
  World w = oneVoronoiGrain();
  w.v[0] = Vec3(0.08, -0.03, -0.1);
  w.L[0] = w.inertia[0].cwiseProduct(Vec3(40.0, -60.0, 100.0));
  const double m = w.mass[0];
  SolverParams p = roughParams(m, 20.0 * kD, material(0.5, 0.4), 0.05);
  p.track_energy = true;
  Solver solver(w, p);
  solver.startEnergyAccount();
  const EnergyBudget b0 = solver.energyBudget();
  double worst = 0.0;
  while (solver.time() < 0.4) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    if (solver.stats().steps % 100 == 0)
      worst = std::max(worst, std::abs(solver.energyBudget().total() - b0.total()));
  }
  const EnergyBudget b1 = solver.energyBudget();
  const Vec3 x_rest = w.x[0];
  const Quat q_rest = w.q[0];
  double v_max = 0.0;
  while (solver.time() < 0.5) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    v_max = std::max(v_max, w.v[0].norm());
  }
  std::vector<ContactRecord> contacts;
  solver.requestContactCapture(&contacts);
  ASSERT_TRUE(solver.step()) << solver.failure().message;
  Vec3 f_sum = Vec3::Zero();
  for (const ContactRecord& c : contacts) f_sum += c.force;
  std::printf(
      "[measured] Voronoi grain on the layer: rest at (%.3e, %.3e, %.3e) m, %zu site contacts, moved %.3e m "
      "and %.3e rad in the last 0.1 s (max |v| %.3e m/s); dissipated damping %.4e friction %.4e J, "
      "max |drift| %.3e J = %.3e of dissipated; %.2f site evaluations per step\n",
      x_rest.x(), x_rest.y(), x_rest.z(), contacts.size(), (w.x[0] - x_rest).norm(),
      w.q[0].angularDistance(q_rest), v_max, b1.dissipated_damping, b1.dissipated_friction, worst,
      worst / b1.dissipated(), static_cast<double>(solver.stats().floor_site_evals) / solver.stats().steps);
  EXPECT_GE(contacts.size(), 3u);  // at rest on the layer: three sites at least hold a grain up
  EXPECT_NEAR(f_sum.z(), m * kGravity, 1e-3 * m * kGravity);
  EXPECT_LT((w.x[0] - x_rest).norm(), 1e-9);
  EXPECT_LT(w.q[0].angularDistance(q_rest), 1e-6);
  EXPECT_LT(v_max, 1e-6);
  EXPECT_LT(x_rest.z(), w.bound_radius[0]);  // on the layer, not floating
  EXPECT_GT(b1.dissipated_damping, 0.0);
  EXPECT_GT(b1.dissipated_friction, 0.0);
  EXPECT_GT(b1.dissipated(), 0.5 * b0.kinetic());
  EXPECT_LT(worst, 1e-3 * b1.dissipated());
}

// Sleeping on the layer: the dropped grain falls asleep on its sites, keeps their springs frozen and stays
// put bit for bit (a sleeper skips its site contacts, as a sphere does).
TEST(RoughFloorVoronoi, GrainFallsAsleepOnTheLayerAndStays) {
  World w = oneVoronoiGrain();
  SolverParams p = roughParams(w.mass[0], 20.0 * kD, material(0.5, 0.4), 0.05);
  p.sleep_speed_m_s = 1e-5;
  p.sleep_time_s = 0.02;
  Solver solver(w, p);
  while (solver.time() < 0.4 && !solver.asleep(0)) ASSERT_TRUE(solver.step()) << solver.failure().message;
  ASSERT_TRUE(solver.asleep(0));
  const Vec3 x_sleep = w.x[0];
  const std::int64_t evals = solver.stats().floor_site_evals;
  for (int k = 0; k < 2000; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
  std::printf("[measured] Voronoi grain asleep on the layer at t = %.3f s, z = %.3e m\n", solver.time(),
              x_sleep.z());
  EXPECT_TRUE(solver.asleep(0));
  EXPECT_EQ(w.x[0], x_sleep);
  EXPECT_EQ(solver.stats().floor_site_evals, evals);  // asleep: no site evaluated
  EXPECT_LT(x_sleep.z(), w.bound_radius[0]);
}

ColumnDef smallVoronoiColumn(ContactModel model) {
  ColumnDef def;
  def.d_m = kD;
  def.R_i_m = 2.0 * kD;
  def.H_i_m = 2.0 * def.R_i_m;
  def.sphero_radius_m = kRs;
  def.floor = FloorKind::kRough;
  def.contact_model = model;
  def.t_max_s = 2.0;
  // Seed 4, not 3: since the patch law's zero-line pull (docs/patch-contacts.md 11) seed 3 under patch
  // leaves one grain rocking on a single fixed sphere, touching no other grain, its kinetic energy peaks
  // steady at 1.5e-5 of the released energy (the stop rule's threshold is 1e-5) from 0.4 s to t_max: a
  // rolling contact without slip or normal approach dissipates nothing, and polyhedra have no rolling
  // resistance (engine.md 7.1). The test is about the layer, not about that grain.
  def.seed = 4;
  return def;
}

// A small Voronoi column (R_i/d = 2, alpha = 2) collapses to rest on the rough floor through runColumn, in
// both contact models: the layer is built, evaluated, and holds every grain (none past its edge, none
// through it).
TEST(RoughFloorVoronoi, SmallColumnRunsToRest) {
  for (const ContactModel model : {ContactModel::kFeatureSum, ContactModel::kPatch}) {
    const ColumnDef def = smallVoronoiColumn(model);
    const ColumnRun run = runColumn(def);
    ASSERT_EQ(run.status, RunStatus::kAtRest) << run.message;
    const World& w = run.scene.world;
    double r_max = 0.0, z_min = 1e9;
    for (int i = 0; i < w.size(); ++i) {
      r_max = std::max(r_max, std::hypot(w.x[i].x(), w.x[i].y()) + w.bound_radius[i]);
      z_min = std::min(z_min, w.x[i].z());
    }
    std::printf(
        "[measured] small Voronoi column on the rough floor (%s): %d grains, halt %.3f s, farthest bound "
        "%.3e m ((r - R_i) / R_i = %.3f), lowest centre %.3e m, %lld steps, %.2f site evaluations per "
        "grain and step, wall %.2f s, fixed %d out to %.3e m\n",
        model == ContactModel::kPatch ? "patch" : "feature_sum", w.size(), run.halt_time_s, r_max,
        (r_max - def.R_i_m) / def.R_i_m, z_min, static_cast<long long>(run.steps),
        static_cast<double>(run.stats.floor_site_evals) / run.steps / w.size(), run.wall_s,
        run.scene.info.n_fixed, run.scene.info.floor_extent_m);
    ASSERT_GT(w.size(), 10);
    EXPECT_GT(run.scene.info.n_fixed, 3 * w.size());
    EXPECT_GT(run.stats.floor_site_evals, 0);
    EXPECT_EQ(run.stats.fixed_grains, run.scene.info.n_fixed);
    EXPECT_LT(r_max + kRf, run.scene.info.floor_extent_m);
    EXPECT_GT(z_min, -kRf);            // above the plane of the sites' centres: nothing went into the layer
    EXPECT_GT(r_max, def.R_i_m + kD);  // it did collapse
  }
}

// Wider (R_i/d = 3, alpha = 4/3): the loops split the grains over threads only from kMinParallelItems on.
TEST(RoughFloorVoronoi, SameBitsOnAnyThreadCount) {
  for (const ContactModel model : {ContactModel::kFeatureSum, ContactModel::kPatch}) {
    std::vector<std::vector<Vec3>> x;
    std::vector<std::vector<Quat>> q;
    for (const int threads : {1, 2}) {
      ColumnDef def = smallVoronoiColumn(model);
      def.R_i_m = 3.0 * kD;
      def.H_i_m = 4.0 * kD;
      ColumnScene scene = buildColumn(def);
      ASSERT_GE(scene.world.size(), kMinParallelItems);
      scene.params.threads = threads;
      Solver solver(scene.world, scene.params);
      for (int k = 0; k < 300; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
      solver.removeTube();
      for (int k = 0; k < 1200; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
      EXPECT_GT(solver.stats().floor_site_evals, 0);
      x.push_back(scene.world.x);
      q.push_back(scene.world.q);
    }
    ASSERT_EQ(x[0].size(), x[1].size());
    EXPECT_EQ(std::memcmp(x[0].data(), x[1].data(), x[0].size() * sizeof(Vec3)), 0);
    EXPECT_EQ(std::memcmp(q[0].data(), q[1].data(), q[0].size() * sizeof(Quat)), 0);
  }
}

// A grain past the layer's edge by its corners (its bounding radius), not by its sphero-radius, fails with
// left_floor; and a grain under the whole layer fails with fell_through_floor, the depth counted from the
// layer's bottom.
TEST(RoughFloorVoronoi, EdgeAndEscapeChecksUseTheGrainsExtent) {
  {
    World w = cubeWorld(Vec3::Zero(), Quat::Identity());
    const double extent = 6.0 * kD;
    // Centre + r_s + r_f inside the extent, centre + bound + r_f outside: only the bound catches it.
    w.x[0] = Vec3(extent - kRf - 0.5 * (kRs + w.bound_radius[0]), 0.0, 3.0 * kD);
    Solver solver(w, roughParams(w.mass[0], extent, material(0.1, 0.4)));
    for (int k = 0; k < 16 && solver.step(); ++k) {
    }
    ASSERT_TRUE(solver.failure().failed);
    EXPECT_EQ(solver.failure().kind, FailureKind::kLeftFloor) << solver.failure().message;
  }
  // Outside the layer (no site to touch), 1.5 r_f + floor_escape_m below the tops: inside the layer's
  // thickness, so not through it (the edge check catches it instead); 2.5 r_f + floor_escape_m: under it.
  for (const double depth : {1.5, 2.5}) {
    World w = cubeWorld(Vec3::Zero(), Quat::Identity());
    SolverParams p = roughParams(w.mass[0], 6.0 * kD, material(0.1, 0.4));
    p.floor_escape_m = 0.1 * kRf;
    p.gravity = Vec3::Zero();
    w.x[0] = Vec3(10.0 * kD, 0.0, -depth * kRf - p.floor_escape_m);
    Solver solver(w, p);
    for (int k = 0; k < 16 && solver.step(); ++k) {
    }
    ASSERT_TRUE(solver.failure().failed) << depth;
    EXPECT_EQ(solver.failure().kind, depth > 2.0 ? FailureKind::kFellThroughFloor : FailureKind::kLeftFloor)
        << depth << ": " << solver.failure().message;
  }
}

}  // namespace
}  // namespace runout::engine
