// Diagnostics of the R95 question (docs/patch-contacts.md 11): why the front grains of Voronoi columns ran
// further under `patch` than under `feature_sum`. Not in ctest (minutes, and they print rather than assert;
// the regression test is PatchFloor.StripPatchForceIsTheGradientOfItsEnergy in test_engine). Run by hand:
//   build/release/tests/test_patch_front --gtest_filter='PatchFront.<name>'
// - LoneGrainLaunchedAlongTheFloor, GrainDroppedWithForwardSpeed: travel to rest of lone Voronoi grains
//   (sliding, rolling, landing), both laws, and each run's energy budget drift;
// - GrainGrainImpacts, NeighbourFaceImpacts: kinetic energy kept by free grain-grain impacts (random poses;
//   neighbouring cells face to face);
// - ColumnTracks (MODEL=p|f SEED=n): an R_i/d 2.5, alpha 4 column with the energy budget every 20 ms and the
//   tracks of its front grains;
// - DebugDriftOnFloor (GI, GO: grain and pose): the drift of one landing split by the floor manifold's kind;
// - RoughSmallColumn (TEND): RoughFloorVoronoi.SmallColumnRunsToRest's column under patch, the kinetic
//   energy and the fastest grain every 20 ms, with that grain's grain contacts at the end.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "engine/contact/contact_law.h"
#include "engine/scene/column.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;
constexpr double kKn = 4000.0;

ContactMaterial material(double e, double mu) {
  ContactMaterial m;
  m.k_n = kKn;
  m.k_t = 0.5 * kKn;
  m.zeta = dampingRatioForRestitution(e);
  m.mu = mu;
  return m;
}

World columnCells(std::uint64_t seed) {
  ColumnDef def;
  def.d_m = kD;
  def.R_i_m = 2.5 * kD;
  def.H_i_m = 2.5 * kD;
  def.sphero_radius_m = 0.05 * kD;
  def.seed = seed;
  ColumnScene scene = buildColumn(def);
  EXPECT_TRUE(scene.info.build_error.empty()) << scene.info.build_error;
  updateWorldGeometry(scene.world);
  return scene.world;
}

/// A built column released at rest with the energy account on: the tube removed, every grain still, the
/// account primed (the common start of the column diagnostics below).
struct ReleasedColumn {
  ColumnScene scene;
  Solver solver;
  explicit ReleasedColumn(const ColumnDef& def)
      : scene(withEnergy(buildColumn(def))), solver(scene.world, scene.params) {
    World& w = scene.world;
    solver.removeTube();
    for (int i = 0; i < w.size(); ++i) w.v[i].setZero(), w.L[i].setZero();
    updateAngularVelocity(w);
    solver.startEnergyAccount();
  }
  static ColumnScene withEnergy(ColumnScene s) {
    s.params.track_energy = true;
    return s;
  }
};

/// The core of grain g of `cells` in its body frame (vertices and face rings).
ConvexPolyhedron cellCore(const World& cells, int g) {
  const ShapeTable& s = cells.shapes;
  ConvexPolyhedron core;
  for (int v = s.vert_begin[g]; v < s.vert_begin[g + 1]; ++v) core.vertices.push_back(s.vert_body[v]);
  for (int f = s.face_begin[g]; f < s.face_begin[g + 1]; ++f) {
    std::vector<int> ring;
    for (int k = s.face_vert_begin[f]; k < s.face_vert_begin[f + 1]; ++k)
      ring.push_back(s.face_vert[k] - s.vert_begin[g]);
    core.faces.push_back(ring);
  }
  return core;
}

/// Adds grain g of `cells` to w at x, turned by q.
void addCell(World& w, const World& cells, int g, const Quat& q, const Vec3& x) {
  addPolyGrain(w, cellCore(cells, g), cells.radius[g], cells.mass[g], cells.inertia[g], x, q,
               cells.volume[g]);
}

/// Grain i of `cells` alone, turned by q, its lowest dilated point at height -1e-7 m (just touching).
World lone(const World& cells, int i, const Quat& q) {
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  double zmin = 1e9;
  for (const Vec3& v : cellCore(cells, i).vertices) zmin = std::min(zmin, (q * v).z());
  addCell(w, cells, i, q, Vec3(0, 0, -zmin + cells.radius[i]));
  updateWorldGeometry(w);
  return w;
}

SolverParams params(ContactModel model, double m, double e, double mu, double dt_safety) {
  SolverParams p;
  p.contact_model = model;
  p.dt_s = dt_safety * std::sqrt(m / kKn);
  p.floor = true;
  p.grain_grain = material(e, mu);
  p.grain_floor = material(e, mu);
  p.grain_tube = material(e, 0.0);
  p.track_energy = true;
  return p;
}

struct Travel {
  double dist, t, ke_end;
  EnergyBudget b;
};

/// Settle the grain (no launch) for t_settle, then give it v0 along x (and omega about y), run to rest.
Travel launch(World w, ContactModel model, double v0, double omega_y, double e, double mu) {
  SolverParams p = params(model, w.mass[0], e, mu, 0.05);
  Solver solver(w, p);
  for (int k = 0; k < static_cast<int>(0.05 / p.dt_s); ++k) solver.step();
  const Vec3 x0 = w.x[0];
  w.v[0] = Vec3(v0, 0, 0);
  w.L[0] = Vec3::Zero();
  // omega about world y: L = I_world omega
  {
    const Eigen::Matrix3d R = w.q[0].toRotationMatrix();
    const Eigen::Matrix3d Iw = R * w.inertia[0].asDiagonal() * R.transpose();
    w.L[0] = Iw * Vec3(0, omega_y, 0);
  }
  solver.startEnergyAccount();
  double t = 0, quiet = 0;
  const double ke_stop = 1e-6 * 0.5 * w.mass[0] * v0 * v0;
  while (t < 2.0) {
    if (!solver.step()) break;
    t += p.dt_s;
    const EnergyBudget b = solver.energyBudget();
    quiet = b.kinetic() < ke_stop ? quiet + p.dt_s : 0.0;
    if (quiet > 0.02) break;
  }
  const Vec3 dx = w.x[0] - x0;
  return {std::hypot(dx.x(), dx.y()), t, solver.energyBudget().kinetic(), solver.energyBudget()};
}

TEST(PatchFront, LoneGrainLaunchedAlongTheFloor) {
  const World cells = columnCells(1);
  const double mu = 0.4, e = 0.1;
  for (const double v0 : {0.1, 0.3}) {
    for (const double roll : {0.0, 1.0}) {
      double sum_f = 0, sum_p = 0;
      int n = 0;
      for (int i = 0; i < std::min(8, cells.size()); ++i) {
        for (int o = 0; o < 3; ++o) {
          const Quat q =
              Quat(Eigen::AngleAxisd(0.7 * o + 0.3 * i, Vec3(0.3, 0.5, 0.8).normalized())) * cells.q[i];
          const World w = lone(cells, i, q);
          const double r = w.bound_radius[0];
          const double om = roll * v0 / (0.5 * kD);
          const Travel f = launch(w, ContactModel::kFeatureSum, v0, om, e, mu);
          const Travel pt = launch(w, ContactModel::kPatch, v0, om, e, mu);
          std::printf(
              "grain %d o %d v0 %.1f roll %.0f: feature %.3f d (t %.3f, fric %.2e damp %.2e)  patch %.3f d "
              "(t %.3f, "
              "fric %.2e damp %.2e) r %.2f\n",
              i, o, v0, roll, f.dist / kD, f.t, f.b.dissipated_friction, f.b.dissipated_damping, pt.dist / kD,
              pt.t, pt.b.dissipated_friction, pt.b.dissipated_damping, r / kD);
          sum_f += f.dist, sum_p += pt.dist, ++n;
        }
      }
      std::printf(
          "[measured] v0 %.1f roll %.0f: mean travel feature %.4f d, patch %.4f d (%+.1f %%), slide "
          "v0^2/2mug %.4f d\n",
          v0, roll, sum_f / n / kD, sum_p / n / kD, 100 * (sum_p / sum_f - 1),
          v0 * v0 / (2 * mu * kGravity) / kD);
    }
  }
}

}  // namespace
}  // namespace runout::engine

namespace runout::engine {
namespace {

// A 2.5:4 column under one law: per-grain track of r, z, speed, |omega| every 0.01 s; the front grains'
// tracks and the energy split at the end.
void columnTracks(ContactModel model, std::uint64_t seed) {
  ColumnDef def;
  def.d_m = kD;
  def.R_i_m = 2.5 * kD;
  def.H_i_m = 4.0 * def.R_i_m;
  def.sphero_radius_m = 0.05 * kD;
  def.contact_model = model;
  def.seed = seed;
  def.t_max_s = 1.0;
  ReleasedColumn col(def);
  const ColumnScene& scene = col.scene;
  World& w = col.scene.world;
  Solver& solver = col.solver;
  const double dt = scene.params.dt_s;
  const int every = static_cast<int>(std::lround(0.005 / dt));
  std::vector<std::vector<std::array<double, 4>>> track(w.size());
  const double pe0 = potentialEnergy(w);
  const double pe0_total = solver.energyBudget().total();
  double below = -1;
  for (long k = 0;; ++k) {
    if (k % (4 * every) == 0) {
      const EnergyBudget b = solver.energyBudget();
      double zt = 0, vh = 0;
      int nt = 0;
      for (int i = 0; i < w.size(); ++i)
        if (track[i].size() > 0 && track[i][0][1] > 6.0)
          zt += w.x[i].z() / kD, vh += std::hypot(w.v[i].x(), w.v[i].y()), ++nt;
      std::printf(
          "  t %.3f KE %.3e PE %.3e el %.3e fric %.3e damp %.3e drift %.2e | top grains (z0>6d, %d) mean z "
          "%.2f d, mean v_h %.3f\n",
          solver.time(), b.kinetic(), b.potential, b.elastic(), b.dissipated_friction, b.dissipated_damping,
          b.total() - pe0_total, nt, zt / std::max(1, nt), vh / std::max(1, nt));
    }
    if (k % every == 0) {
      for (int i = 0; i < w.size(); ++i)
        track[i].push_back(
            {std::hypot(w.x[i].x(), w.x[i].y()) / kD, w.x[i].z() / kD, w.v[i].norm(), w.omega[i].norm()});
    }
    if (!solver.step()) break;
    const double t = solver.time();
    const double ke = kineticEnergy(w).total();
    if (ke < 1e-5 * pe0) {
      if (below < 0) below = t;
    } else {
      below = -1;
    }
    if ((t > 0.1 && below >= 0 && t - below > 0.05) || t > 1.0) break;
  }
  std::vector<int> idx(w.size());
  for (int i = 0; i < w.size(); ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return track[a].back()[0] > track[b].back()[0]; });
  const EnergyBudget b = solver.energyBudget();
  std::printf("[column %s seed %llu] t_end %.3f, %d grains, fric %.3e damp %.3e (PE0 %.3e)\n",
              model == ContactModel::kPatch ? "patch" : "feature", static_cast<unsigned long long>(seed),
              solver.time(), w.size(), b.dissipated_friction, b.dissipated_damping, pe0);
  const int n95 = static_cast<int>(0.05 * w.size());
  std::printf("  final r/d of top %d:", 2 * n95);
  for (int j = 0; j < 2 * n95; ++j) std::printf(" %.2f", track[idx[j]].back()[0]);
  std::printf("\n");
  for (int j = 0; j < 10; ++j) {
    const int i = idx[j];
    std::printf("  grain %d:", i);
    for (size_t s = 0; s < std::min<size_t>(track[i].size(), 70); s += 1)
      std::printf(" [%.2f %.2f %.2f %.0f]", track[i][s][0], track[i][s][1], track[i][s][2], track[i][s][3]);
    std::printf("\n");
  }
}

TEST(PatchFront, ColumnTracks) {
  const char* m = std::getenv("MODEL");
  const char* s = std::getenv("SEED");
  columnTracks(m && m[0] == 'p' ? ContactModel::kPatch : ContactModel::kFeatureSum, s ? std::atoi(s) : 3);
}

}  // namespace
}  // namespace runout::engine

namespace runout::engine {
namespace {

/// Grains i and j of `cells` in free space, B shot at A along -x with speed v and lateral offset b (fraction
/// of the bound radius): KE after / KE before in the centre-of-mass frame.
double pairImpact(const World& cells, int i, int j, const Quat& qa, const Quat& qb, double v, double b,
                  ContactModel model, double e, double mu, int* touched) {
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  auto add = [&](int g, const Quat& q, const Vec3& x) { addCell(w, cells, g, q, x); };
  const Vec3 o(0.01, 0.01, 0.01);
  add(i, qa, o);
  updateWorldGeometry(w);
  const double ra = w.bound_radius[0];
  add(j, qb, Vec3(0, 0, 0));
  updateWorldGeometry(w);
  const double rb = w.bound_radius[1];
  w.x[1] = o + Vec3(b * (ra + rb), 0, ra + rb + 0.05 * kD);
  updateWorldGeometry(w);
  SolverParams p = params(model, std::min(w.mass[0], w.mass[1]), e, mu, 0.05);
  p.floor = false;
  p.gravity = Vec3::Zero();
  const double m0 = w.mass[0], m1 = w.mass[1];
  w.v[0] = Vec3(0, 0, v * m1 / (m0 + m1));
  w.v[1] = Vec3(0, 0, -v * m0 / (m0 + m1));
  Solver solver(w, p);
  const double ke0 = kineticEnergy(w).total();
  const double t_end = (0.05 * kD + ra + rb) / v * 3.0;
  const Vec3 v1 = w.v[1];
  for (double time = 0; time < t_end; time += p.dt_s)
    if (!solver.step()) {
      if (std::getenv("DBG")) std::printf("fail %s\n", solver.failure().message.c_str());
      break;
    }
  *touched = (w.v[1] - v1).norm() > 1e-6 * v;
  if (std::getenv("DBG"))
    std::printf("dbg x1 %.3e %.3e v1 %.3e %.3e x0z %.3e ra %.3e rb %.3e steps %lld\n", w.x[1].x(), w.x[1].z(),
                w.v[1].x(), w.v[1].z(), w.x[0].z(), ra, rb, static_cast<long long>(solver.stats().steps));
  return kineticEnergy(w).total() / ke0;
}

TEST(PatchFront, GrainGrainImpacts) {
  const World cells = columnCells(1);
  for (const double mu : {0.0, 0.4}) {
    double sf = 0, sp = 0, sf2 = 0, sp2 = 0;
    int n = 0;
    for (int k = 0; k < 40; ++k) {
      const int i = k % 8, j = (3 * k + 1) % 8;
      const Quat qa = Quat(Eigen::AngleAxisd(0.9 * k, Vec3(0.3, 0.5, 0.8).normalized()));
      const Quat qb = Quat(Eigen::AngleAxisd(1.3 * k + 0.2, Vec3(-0.6, 0.2, 0.7).normalized()));
      const double b = 0.35 * std::sin(2.1 * k);
      int tf = 0, tp = 0;
      const double f = pairImpact(cells, i, j, qa, qb, 0.3, b, ContactModel::kFeatureSum, 0.1, mu, &tf);
      const double pt = pairImpact(cells, i, j, qa, qb, 0.3, b, ContactModel::kPatch, 0.1, mu, &tp);
      if (!tf || !tp) continue;
      std::printf("impact %d (mu %.1f b %.2f): KE ratio feature %.4f patch %.4f\n", k, mu, b, f, pt);
      sf += f, sp += pt, sf2 += f * f, sp2 += pt * pt, ++n;
    }
    std::printf("[measured] mu %.1f: %d impacts, mean KE after/before feature %.4f patch %.4f\n", mu, n,
                sf / n, sp / n);
  }
}

}  // namespace
}  // namespace runout::engine

namespace runout::engine {
namespace {

double g_drift = 0, g_scale = 0;
/// Grain dropped from height h (lowest point) with horizontal speed vx and spin omega0: distance along the
/// floor from the landing point to rest, and speed just after the first landing.
Travel dropLaunch(World w, ContactModel model, double h, double vx, const Vec3& omega0, double e, double mu,
                  double* x_land) {
  w.x[0].z() += h;
  w.v[0] = Vec3(vx, 0, 0);
  {
    const Eigen::Matrix3d R = w.q[0].toRotationMatrix();
    w.L[0] = R * w.inertia[0].asDiagonal() * R.transpose() * omega0;
  }
  SolverParams p = params(model, w.mass[0], e, mu, 0.05);
  Solver solver(w, p);
  solver.startEnergyAccount();
  const double tot0 = solver.energyBudget().total();
  const double x0 = w.x[0].x();
  double t = 0, quiet = 0;
  const double ke_stop = 1e-6 * 0.5 * w.mass[0] * vx * vx;
  *x_land = -1;
  while (t < 2.0) {
    if (!solver.step()) break;
    t += p.dt_s;
    if (*x_land < 0 && w.force[0].z() > 0) *x_land = w.x[0].x() - x0;
    const EnergyBudget b = solver.energyBudget();
    quiet = b.kinetic() < ke_stop ? quiet + p.dt_s : 0.0;
    if (quiet > 0.02) break;
  }
  g_drift = solver.energyBudget().total() - tot0;
  g_scale = solver.energyBudget().dissipated();
  return {w.x[0].x() - x0, t, solver.energyBudget().kinetic(), solver.energyBudget()};
}

TEST(PatchFront, GrainDroppedWithForwardSpeed) {
  const World cells = columnCells(1);
  const double mu = 0.4, e = 0.1;
  for (const double h : {1.0, 4.0}) {
    for (const double vx : {0.2, 0.4}) {
      double sum_f = 0, sum_p = 0, s2f = 0, s2p = 0, drift_fs = 0, drift_ps = 0, drift_pmax = 0;
      int n = 0;
      for (int i = 0; i < std::min(8, cells.size()); ++i) {
        for (int o = 0; o < 4; ++o) {
          const Quat q =
              Quat(Eigen::AngleAxisd(0.7 * o + 0.3 * i, Vec3(0.3, 0.5, 0.8).normalized())) * cells.q[i];
          const World w = lone(cells, i, q);
          const Vec3 om(10.0 * std::sin(1.3 * o + i), 30.0 * std::cos(0.7 * i + o),
                        5.0 * std::sin(i + 2.0 * o));
          double xf = 0, xp = 0;
          const Travel f = dropLaunch(w, ContactModel::kFeatureSum, h * kD, vx, om, e, mu, &xf);
          const double drift_f = g_drift / g_scale;
          const Travel pt = dropLaunch(w, ContactModel::kPatch, h * kD, vx, om, e, mu, &xp);
          const double drift_p = g_drift / g_scale;
          if (std::getenv("DBG"))
            std::printf("    drift/dissipated feature %+.2e patch %+.2e\n", drift_f, drift_p);
          drift_fs += drift_f, drift_ps += drift_p, drift_pmax = std::max(drift_pmax, drift_p);
          if (std::getenv("DBG"))
            std::printf(
                "  grain %d o %d h %.0f vx %.1f: feature %.3f d (land %.3f, fric %.2e damp %.2e)  patch %.3f "
                "d (land %.3f, fric %.2e damp %.2e)\n",
                i, o, h, vx, f.dist / kD, xf / kD, f.b.dissipated_friction, f.b.dissipated_damping,
                pt.dist / kD, xp / kD, pt.b.dissipated_friction, pt.b.dissipated_damping);
          const double df = f.dist - xf, dp = pt.dist - xp;
          sum_f += df, sum_p += dp, s2f += df * df, s2p += dp * dp, ++n;
        }
      }
      const double mf = sum_f / n, mp = sum_p / n;
      std::printf(
          "[measured] dropped from %.0f d at vx %.1f m/s: mean travel after landing feature %.3f d (sd "
          "%.3f), patch %.3f d (sd %.3f), %+.1f %%\n",
          h, vx, mf / kD, std::sqrt(s2f / n - mf * mf) / kD, mp / kD, std::sqrt(s2p / n - mp * mp) / kD,
          100 * (mp / mf - 1));
      std::printf(
          "[measured]   budget drift / dissipated: feature mean %+.2e, patch mean %+.2e (largest %+.2e)\n",
          drift_fs / n, drift_ps / n, drift_pmax);
    }
  }
}

}  // namespace
}  // namespace runout::engine

namespace runout::engine {
namespace {

/// Two neighbouring cells of the column in their own poses (their cores exactly 2 r_s apart across the
/// shared face), B moved away by `gap` along the line of centres and shot back at relative speed v (along
/// the line of centres, plus vt across it): KE after / before.
double neighbourImpact(const World& cells, int i, int j, double v, double vt, ContactModel model, double mu,
                       double gap, bool dbg) {
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const Vec3 o(0.02, 0.02, 0.02);
  auto add = [&](int g, const Vec3& x) { addCell(w, cells, g, cells.q[g], x); };
  const Vec3 dx = cells.x[j] - cells.x[i];
  const Vec3 n = dx.normalized();
  Vec3 t = n.cross(Vec3::UnitZ());
  t = t.norm() > 1e-6 ? Vec3(t.normalized()) : Vec3::UnitX();
  add(i, o);
  add(j, o + dx + gap * n);
  updateWorldGeometry(w);
  SolverParams p = params(model, std::min(w.mass[0], w.mass[1]), 0.1, mu, 0.05);
  p.floor = false;
  p.gravity = Vec3::Zero();
  const double m0 = w.mass[0], m1 = w.mass[1];
  const Vec3 vr = -v * n + vt * t;  // velocity of B relative to A
  w.v[0] = -vr * m1 / (m0 + m1);
  w.v[1] = vr * m0 / (m0 + m1);
  Solver solver(w, p);
  const double ke0 = kineticEnergy(w).total();
  const double t_end = 4.0 * gap / v + 0.002;
  int steps_touching = 0;
  double ke_min = ke0;
  for (double time = 0; time < t_end; time += p.dt_s) {
    if (!solver.step()) {
      std::printf("fail %s\n", solver.failure().message.c_str());
      break;
    }
    if (w.force[1].norm() > 0) ++steps_touching;
    ke_min = std::min(ke_min, kineticEnergy(w).total());
  }
  const double vn_after = (w.v[1] - w.v[0]).dot(n), vt_after = (w.v[1] - w.v[0]).dot(t);
  if (dbg)
    std::printf(
        "    pair %d-%d %s: e_n %.4f, vt %.4f -> %.4f, KE ratio %.4f, rot share %.3f, touching %d steps\n", i,
        j, model == ContactModel::kPatch ? "patch  " : "feature", vn_after / v, vt, vt_after,
        kineticEnergy(w).total() / ke0,
        kineticEnergy(w).rotational / std::max(1e-300, kineticEnergy(w).total()), steps_touching);
  return kineticEnergy(w).total() / ke0;
}

TEST(PatchFront, NeighbourFaceImpacts) {
  const World cells = columnCells(1);
  for (const double vt : {0.0, 0.3}) {
    for (const double mu : {0.0, 0.4}) {
      double sf = 0, sp = 0;
      int n = 0;
      for (int i = 0; i < cells.size() && n < 16; ++i) {
        for (int j = i + 1; j < cells.size() && n < 16; ++j) {
          if ((cells.x[j] - cells.x[i]).norm() > 1.15 * kD) continue;
          const bool dbg = std::getenv("DBG") != nullptr;
          sf += neighbourImpact(cells, i, j, 0.3, vt, ContactModel::kFeatureSum, mu, 0.02 * kD, dbg);
          sp += neighbourImpact(cells, i, j, 0.3, vt, ContactModel::kPatch, mu, 0.02 * kD, dbg);
          ++n;
        }
      }
      std::printf(
          "[measured] neighbour faces, v_n 0.3 m/s, v_t %.1f, mu %.1f: %d pairs, mean KE ratio feature %.4f "
          "patch %.4f\n",
          vt, mu, n, sf / n, sp / n);
    }
  }
}

}  // namespace
}  // namespace runout::engine

#include "contact/patch_contacts.h"

namespace runout::engine {
namespace {

TEST(PatchFront, DebugDriftOnFloor) {
  const World cells = columnCells(1);
  const int i = std::getenv("GI") ? std::atoi(std::getenv("GI")) : 2;
  const int o = std::getenv("GO") ? std::atoi(std::getenv("GO")) : 3;
  const double h = 1.0, vx = 0.2;
  const Quat q = Quat(Eigen::AngleAxisd(0.7 * o + 0.3 * i, Vec3(0.3, 0.5, 0.8).normalized())) * cells.q[i];
  World w = lone(cells, i, q);
  const Vec3 om(10.0 * std::sin(1.3 * o + i), 30.0 * std::cos(0.7 * i + o), 5.0 * std::sin(i + 2.0 * o));
  w.x[0].z() += h * kD;
  w.v[0] = Vec3(vx, 0, 0);
  {
    const Eigen::Matrix3d R = w.q[0].toRotationMatrix();
    w.L[0] = R * w.inertia[0].asDiagonal() * R.transpose() * om;
  }
  SolverParams p = params(ContactModel::kPatch, w.mass[0], 0.1, 0.4, 0.05);
  Solver solver(w, p);
  solver.startEnergyAccount();
  PatchContacts pc;
  pc.init(w);
  Wall floor;
  floor.shape = Wall::Shape::kPlaneZ0;
  double prev = solver.energyBudget().total();
  const double tot0 = prev;
  double sum_by_kind[4] = {0, 0, 0, 0};
  for (int k = 0; k < 200000; ++k) {
    if (!solver.step()) break;
    const EnergyBudget b = solver.energyBudget();
    const double inc = b.total() - prev;
    prev = b.total();
    BlendedManifold man;
    wallManifold(pc.core(w, 0), floor, man);
    PatchManifold face;
    const bool has_face = facePlanePatch(pc.core(w, 0), Vec3(0, 0, -1), 0.0, face);
    const double beta = has_face ? patchBlendWeight(face.face_angle_rad) : 0.0;
    const int cls = man.count == 0 ? 0 : (!has_face ? 1 : (beta >= 1.0 ? 3 : 2));
    sum_by_kind[cls] += inc;
    if (std::abs(inc) > 2e-11 && std::getenv("DBG"))
      std::printf(
          "t %.5f inc %+.3e pts %d kind %d face %d angle %.2f deg beta %.2f area %.3e z %.4e KE %.3e\n",
          solver.time(), inc, man.count, static_cast<int>(man.kind), has_face,
          has_face ? face.face_angle_rad * 180 / kPi : -1.0, beta, has_face ? face.area : 0.0, w.x[0].z(),
          b.kinetic());
    if (solver.time() > 0.3) break;
  }
  const EnergyBudget b = solver.energyBudget();
  std::printf(
      "[measured] drift %.3e of dissipated %.3e: none %.2e, vertices only %.2e, blend %.2e, full face %.2e\n",
      b.total() - tot0, b.dissipated(), sum_by_kind[0], sum_by_kind[1], sum_by_kind[2], sum_by_kind[3]);
}

}  // namespace
}  // namespace runout::engine

namespace runout::engine {
namespace {

// The small rough-floor column of RoughFloorVoronoi.SmallColumnRunsToRest under patch: kinetic energy and
// the fastest grain every 20 ms.
TEST(PatchFront, RoughSmallColumn) {
  ColumnDef def;
  def.d_m = kD;
  def.R_i_m = 2.0 * kD;
  def.H_i_m = 2.0 * def.R_i_m;
  def.sphero_radius_m = 0.05 * kD;
  def.floor = FloorKind::kRough;
  def.contact_model = ContactModel::kPatch;
  def.seed = 3;
  ReleasedColumn col(def);
  const ColumnScene& scene = col.scene;
  World& w = col.scene.world;
  Solver& solver = col.solver;
  const double total0 = solver.energyBudget().total();
  const double pe0 = potentialEnergy(w);
  const double dt = scene.params.dt_s;
  const int every = static_cast<int>(std::lround(0.02 / dt));
  const double t_end = std::getenv("TEND") ? std::atof(std::getenv("TEND")) : 0.6;
  for (long k = 1; solver.time() < t_end; ++k) {
    if (!solver.step()) break;
    if (k % every == 0) {
      int fast = 0;
      for (int i = 0; i < w.size(); ++i)
        if (w.v[i].norm() + w.omega[i].norm() * kD > w.v[fast].norm() + w.omega[fast].norm() * kD) fast = i;
      const EnergyBudget b = solver.energyBudget();
      std::printf(
          "t %.3f KE/PE0 %.3e fastest %d |v| %.3e |w| %.3e z %.3e r %.3e drift/PE0 %+.3e damp %.4e fric "
          "%.4e\n",
          solver.time(), kineticEnergy(w).total() / pe0, fast, w.v[fast].norm(), w.omega[fast].norm(),
          w.x[fast].z(), std::hypot(w.x[fast].x(), w.x[fast].y()), (b.total() - total0) / pe0,
          b.dissipated_damping, b.dissipated_friction);
      std::fflush(stdout);
      if (solver.time() > t_end - 0.03) {
        PatchContacts pc;
        pc.init(w);
        for (int j = 0; j < w.size(); ++j) {
          if (j == fast) continue;
          BlendedManifold man;
          pairManifold(pc.core(w, std::min(j, fast)), pc.core(w, std::max(j, fast)), man);
          if (man.count == 0) continue;
          double tsum = 0;
          for (int q = 0; q < man.count; ++q) tsum += man.points[q].tension;
          std::printf("  touches %d: %d points, kind %d, tension sum %.3e m, normal z %.3f\n", j, man.count,
                      static_cast<int>(man.kind), tsum, man.normal.z());
        }
        std::printf("  omega %.3e %.3e %.3e\n", w.omega[fast].x(), w.omega[fast].y(), w.omega[fast].z());
      }
    }
  }
}

}  // namespace
}  // namespace runout::engine
