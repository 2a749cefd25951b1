// Recording (engine/scene/record.h) and the solver's energy account (SolverParams::track_energy):
// dissipation against closed forms (a damped bounce loses (1 - e^2) of its impact energy, a block
// sliding to rest loses all of it to friction, a sphere that starts to roll loses 2/7 of it), the budget
// closing to O(dt^2) when nothing dissipates and over a column collapse, contact forces that balance
// the weight, and records made exactly as requested (and not at all when nothing is asked).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "engine/contact/contact_law.h"
#include "engine/scene/column.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"
#include "engine/world/world_builder.h"

namespace runout::engine {
namespace {

constexpr double kD = 0.002;     // grain size [m]
constexpr double kRho = 2650.0;  // [kg/m^3]
constexpr double kKn = 4000.0;   // [N/m]

ContactMaterial material(double e, double mu, double mu_roll = 0.0) {
  ContactMaterial m;
  m.k_n = kKn;
  m.k_t = 0.5 * kKn;
  m.zeta = e < 1.0 ? dampingRatioForRestitution(e) : 0.0;
  m.mu = mu;
  m.mu_roll = mu_roll;
  return m;
}

SolverParams params(double m_min, const ContactMaterial& mat) {
  SolverParams p;
  p.dt_s = 0.05 * std::sqrt(m_min / kKn);
  p.grain_grain = mat;
  p.grain_floor = mat;
  p.grain_tube = mat;
  p.track_energy = true;
  return p;
}

// A cube of edge ~kD (core half-extent h, r_s = 0.1 h) resting face-down on the floor at the
// equilibrium overlap of its four bottom vertices (m g / 4 k_n each).
int addRestingCube(World& w, double x = 0.0) {
  const double half = 0.5 * kD / 1.1;
  const double r_s = 0.1 * half;
  double m = 0.0, vol = 0.0;
  Vec3 inertia;
  boxMass(Vec3::Constant(half), r_s, kRho, m, inertia, vol);
  const double z = half + r_s - m * kGravity / (4.0 * kKn);
  return addPolyGrain(w, boxCore(Vec3::Constant(half)), r_s, m, inertia, Vec3(x, 0, z), Quat::Identity(),
                      vol);
}

void printBudget(const char* what, const EnergyBudget& b) {
  std::printf(
      "[measured] %s: ke %.6e + %.6e, pe %.6e, elastic %.3e (n %.3e t %.3e r %.3e), dissipated damping "
      "%.6e friction %.6e rolling %.6e, total %.9e J\n",
      what, b.ke_trans, b.ke_rot, b.potential, b.elastic(), b.elastic_normal, b.elastic_tangential,
      b.elastic_rolling, b.dissipated_damping, b.dissipated_friction, b.dissipated_rolling, b.total());
}

// A sphere hits the floor at v_in (mu = 0, e = 0.5) with a tangential velocity and spin that friction
// would act on. After it left the floor: dissipated_damping = E(before) - E(after) (the budget, to
// O(dt^2)), and = (1 - e^2) m v_in^2 / 2 within the accuracy of the restitution itself; no friction.
TEST(EnergyAccount, BounceDissipatesOneMinusESquared) {
  constexpr double kE = 0.5;
  World w;
  w.shape = GrainShape::kSphere;
  const double r = 0.5 * kD;
  const double gap = 1e-4;
  addSphereGrain(w, r, kRho, Vec3(0, 0, r + gap));
  const double m = w.mass[0];
  const double v0 = 0.5;
  w.v[0] = Vec3(0.2, 0.0, -v0);
  w.L[0] = w.inertia[0].x() * Vec3(0.0, 0.0, 300.0);  // spin about the normal
  Solver solver(w, params(m, material(kE, 0.0)));
  solver.startEnergyAccount();
  const EnergyBudget b0 = solver.energyBudget();
  bool touched = false;
  int steps = 0;
  while (steps < 100000) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    ++steps;
    if (w.x[0].z() < r) touched = true;
    if (touched && w.x[0].z() > r + 0.5 * gap) break;
  }
  ASSERT_TRUE(touched);
  const EnergyBudget b1 = solver.energyBudget();
  printBudget("bounce, before", b0);
  printBudget("bounce, after", b1);
  const double ke_imp = 0.5 * m * (v0 * v0 + 2.0 * kGravity * gap);  // normal impact energy
  const double expected = (1.0 - kE * kE) * ke_imp;
  const double lost = b0.total() - (b1.kinetic() + b1.potential + b1.elastic());
  // The rebound speed at z = r, from the energy after the bounce (no contact: elastic = 0).
  const double v_out = std::sqrt(2.0 * (b1.ke_trans + b1.potential - m * kGravity * r) / m - 0.2 * 0.2);
  const double e_meas = v_out / std::sqrt(2.0 * ke_imp / m);
  std::printf(
      "[measured] bounce e = %.2f: dissipated_damping %.9e J, lost %.9e J (closure rel %.2e), (1 - e^2) "
      "KE_in %.9e J (rel %+.3e), measured e %.5f, %d steps\n",
      kE, b1.dissipated_damping, lost, (b1.dissipated_damping - lost) / lost, expected,
      (b1.dissipated_damping - expected) / expected, e_meas, steps);
  EXPECT_EQ(b1.elastic(), 0.0);
  // Closure: O(dt^2). Measured over dt_safety = 0.1, 0.05, 0.025, 0.0125 for e = 0.1, 0.5, 0.9: at most
  // 3.7e-3, 5.4e-4, 2.2e-4, 3.9e-5 of the energy lost (it depends on where in a step the contact
  // begins and ends); 5.4e-4 here.
  EXPECT_NEAR(b1.dissipated_damping, lost, 1e-3 * lost);
  // Closed form: the restitution is met to 0.5 % (measured 0.1 %), so 1 - e^2 to 1 %.
  EXPECT_NEAR(b1.dissipated_damping, expected, 1e-2 * expected);
  EXPECT_EQ(b1.dissipated_friction, 0.0);
  EXPECT_EQ(b1.dissipated_rolling, 0.0);
  // The tangential motion and spin are untouched (the test would mean nothing if they were zero).
  EXPECT_EQ(w.v[0].x(), 0.2);
  EXPECT_GT(b1.ke_rot, 0.0);
}

// A cube slides on the floor from v0 with mu_w = 0.3 and comes to rest: all of 1/2 m v0^2 went to
// Coulomb sliding, except what the dashpots took from the rocking that the friction torque causes.
TEST(EnergyAccount, SlidingCubeDissipatesItsKineticEnergyByFriction) {
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  addRestingCube(w);
  const double m = w.mass[0];
  const double v0 = 0.1;
  w.v[0] = Vec3(v0, 0, 0);
  Solver solver(w, params(m, material(0.1, 0.3)));
  solver.startEnergyAccount();
  const EnergyBudget b0 = solver.energyBudget();
  const double t_stop = v0 / (0.3 * kGravity);
  while (solver.time() < 1.5 * t_stop) ASSERT_TRUE(solver.step()) << solver.failure().message;
  const EnergyBudget b1 = solver.energyBudget();
  printBudget("sliding cube, start", b0);
  printBudget("sliding cube, stopped", b1);
  const double ke0 = 0.5 * m * v0 * v0;
  const double drift = b1.total() - b0.total();
  std::printf(
      "[measured] sliding cube v0 = %.2f m/s, mu_w = 0.3: friction %.9e J = %.6f KE0, damping %.3e KE0, "
      "final KE %.3e KE0, budget drift %.3e KE0, distance %.6e m (v0^2 / 2 mu g = %.6e m)\n",
      v0, b1.dissipated_friction, b1.dissipated_friction / ke0, b1.dissipated_damping / ke0,
      b1.kinetic() / ke0, drift / ke0, w.x[0].x(), v0 * v0 / (2 * 0.3 * kGravity));
  EXPECT_LT(b1.kinetic(), 1e-6 * ke0);
  EXPECT_NEAR(drift, 0.0, 1e-4 * ke0);
  EXPECT_NEAR(b1.dissipated_friction, ke0, 2e-3 * ke0);
  EXPECT_GE(b1.dissipated_damping, 0.0);
  EXPECT_EQ(b1.dissipated_rolling, 0.0);
}

// A sphere launched sliding without spin (mu_w = 0.3, no rolling resistance) slips until v = 5/7 v0,
// omega r = v, then rolls: friction took 2/7 of 1/2 m v0^2 (a rolling sphere loses nothing more).
TEST(EnergyAccount, SlidingSphereLosesTwoSeventhsToFrictionBeforeRolling) {
  World w;
  w.shape = GrainShape::kSphere;
  const double r = 0.5 * kD;
  addSphereGrain(w, r, kRho, Vec3(0, 0, r));
  const double m = w.mass[0];
  w.x[0].z() = r - m * kGravity / kKn;  // equilibrium overlap
  const double v0 = 0.1;
  w.v[0] = Vec3(v0, 0, 0);
  Solver solver(w, params(m, material(0.1, 0.3)));
  solver.startEnergyAccount();
  const EnergyBudget b0 = solver.energyBudget();
  const double t_slip = 2.0 * v0 / (7.0 * 0.3 * kGravity);
  while (solver.time() < 2.0 * t_slip) ASSERT_TRUE(solver.step()) << solver.failure().message;
  const EnergyBudget b1 = solver.energyBudget();
  const double ke0 = 0.5 * m * v0 * v0;
  std::printf(
      "[measured] sliding sphere: friction %.9e J = %.6f KE0 (2/7 = %.6f), v = %.6f v0, omega r = %.6f v0, "
      "budget drift %.3e KE0\n",
      b1.dissipated_friction, b1.dissipated_friction / ke0, 2.0 / 7.0, w.v[0].x() / v0,
      w.omega[0].y() * r / v0, (b1.total() - b0.total()) / ke0);
  // v and omega r oscillate about 5/7 v0 on the undamped tangential spring (g_t = 0): measured +-0.2 %.
  EXPECT_NEAR(w.v[0].x(), 5.0 / 7.0 * v0, 5e-3 * v0);
  EXPECT_NEAR(b1.dissipated_friction, 2.0 / 7.0 * ke0, 2e-3 * ke0);
  EXPECT_NEAR(b1.total(), b0.total(), 1e-4 * ke0);
}

// e = 1, mu = 0: nothing dissipates (exactly: no dashpot, no tangential force), and kinetic +
// potential + elastic is conserved to the bounded O(dt^2) error of velocity Verlet.
TEST(EnergyAccount, ElasticFrictionlessConservesEnergy) {
  for (GrainShape shape : {GrainShape::kSphere, GrainShape::kSpheroPolyhedron}) {
    std::mt19937_64 rng(7);
    auto u = [&rng]() { return 2.0 * static_cast<double>(rng() >> 11) * 0x1.0p-53 - 1.0; };
    World w;
    w.shape = shape;
    const double s = shape == GrainShape::kSphere ? 1.3 * kD : 1.8 * kD;  // cubes: bound radius 0.83 d
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) {
          const Vec3 x(i * s + 0.05 * kD * u(), j * s + 0.05 * kD * u(), 0.9 * kD + k * s);
          const int g =
              shape == GrainShape::kSphere ? addSphereGrain(w, 0.5 * kD, kRho, x) : addRestingCube(w, 0.0);
          w.x[g] = x;
          if (shape == GrainShape::kSpheroPolyhedron)
            w.q[g] = Quat(Eigen::AngleAxisd(3.0 * u(), Vec3(u(), u(), u()).normalized()));
          w.v[g] = 0.3 * Vec3(u(), u(), u());
        }
    SolverParams p = params(w.mass[0], material(1.0, 0.0));
    p.tube_radius_m = 0.0;
    Solver solver(w, p);
    solver.startEnergyAccount();
    const double e0 = solver.energyBudget().total();
    const double ke0 = solver.energyBudget().kinetic();
    double max_dev = 0.0, max_el = 0.0;
    for (int k = 1; k <= 20000; ++k) {
      ASSERT_TRUE(solver.step()) << solver.failure().message;
      if (k % 50 == 0) {
        const EnergyBudget b = solver.energyBudget();
        max_dev = std::max(max_dev, std::abs(b.total() - e0));
        max_el = std::max(max_el, b.elastic());
        ASSERT_EQ(b.dissipated_damping, 0.0);
        ASSERT_EQ(b.dissipated_friction, 0.0);
        ASSERT_EQ(b.dissipated_rolling, 0.0);
      }
    }
    std::printf(
        "[measured] elastic frictionless %s: max |E - E0| = %.3e KE0 (E0 %.3e J, KE0 %.3e J), max "
        "elastic %.3e KE0\n",
        shape == GrainShape::kSphere ? "spheres" : "cubes", max_dev / ke0, e0, ke0, max_el / ke0);
    EXPECT_GT(max_el, 1e-3 * ke0);  // they did collide
    EXPECT_LT(max_dev, 2e-3 * ke0);
  }
}

ColumnDef smallColumn(GrainShape model) {
  ColumnDef def;
  def.model = model;
  def.d_m = kD;
  def.sphero_radius_m = 0.05 * kD;
  def.seed = 5;
  if (model == GrainShape::kSphere) {  // about 100 spheres, run to rest
    def.R_i_m = 3.0 * kD;
    def.H_i_m = 2.0 * def.R_i_m;
    def.t_max_s = 1.0;
  } else {  // Voronoi grains are ~100 times dearer a step: a loose column, the first 15 ms of its fall
    def.R_i_m = 2.5 * kD;
    def.H_i_m = 2.0 * def.R_i_m;
    def.kept_fraction = 0.5;
    def.t_max_s = 0.015;
  }
  return def;
}

bool sameBits(const World& a, const World& b) {
  if (a.size() != b.size()) return false;
  for (int i = 0; i < a.size(); ++i) {
    if (std::memcmp(a.x[i].data(), b.x[i].data(), 3 * sizeof(double)) != 0) return false;
    if (std::memcmp(a.v[i].data(), b.v[i].data(), 3 * sizeof(double)) != 0) return false;
    if (std::memcmp(a.L[i].data(), b.L[i].data(), 3 * sizeof(double)) != 0) return false;
  }
  return true;
}

// A column collapse: the budget closes over the whole series to a stated fraction of the energy
// dissipated, each record comes as requested, and recording does not change the trajectory (bitwise).
void checkColumnRecord(GrainShape model, const char* what) {
  const ColumnDef def = smallColumn(model);
  RecordDef rec;
  rec.series_interval_s = 0.001;
  rec.snapshot_times_s = {0.01, 0.0, 0.005};
  rec.final_snapshot = true;
  rec.contact_snapshot_s = 0.0025;
  rec.correlation_time_s = 0.0075;
  const ColumnScene scene = buildColumn(def);
  const ColumnRun run = runScene(scene, def, {}, 1.0, rec);
  const ColumnRun plain = runScene(scene, def);
  ASSERT_NE(run.status, RunStatus::kFailed) << run.message;
  if (model == GrainShape::kSphere) {
    ASSERT_EQ(run.status, RunStatus::kAtRest) << what;
  }
  const RunRecord& r = run.record;
  const double dt = run.dt_s;

  // Budget: ke + pe + elastic + dissipated against its value at release.
  ASSERT_GE(r.series.size(), 2u);
  auto total = [](const SeriesSample& s) {
    return s.ke_trans_J + s.ke_rot_J + s.potential_J + s.elastic_J + s.dissipated_damping_J +
           s.dissipated_friction_J + s.dissipated_rolling_J;
  };
  const SeriesSample& s0 = r.series.front();
  const SeriesSample& s1 = r.series.back();
  const double dissipated = s1.dissipated_damping_J + s1.dissipated_friction_J + s1.dissipated_rolling_J;
  double max_dev = 0.0, max_ke = 0.0;
  for (const SeriesSample& s : r.series) {
    max_dev = std::max(max_dev, std::abs(total(s) - total(s0)));
    max_ke = std::max(max_ke, s.ke_trans_J + s.ke_rot_J);
  }
  std::printf(
      "[measured] %s: %d grains, %lld steps, status %s, wall %.2f s (not recording %.2f s): dissipated "
      "damping %.4e friction %.4e rolling %.4e J (%.4f of PE0 %.4e J), max KE %.3e J, final KE %.3e J, "
      "max |budget - budget(0)| = %.3e of the dissipated, front %.4e -> %.4e m\n",
      what, run.scene.world.size(), static_cast<long long>(run.steps), runStatusName(run.status), run.wall_s,
      plain.wall_s, s1.dissipated_damping_J, s1.dissipated_friction_J, s1.dissipated_rolling_J,
      dissipated / run.released_potential_J, run.released_potential_J, max_ke, s1.ke_trans_J + s1.ke_rot_J,
      max_dev / dissipated, s0.front_radius_m, s1.front_radius_m);
  EXPECT_EQ(s0.ke_trans_J, 0.0);
  EXPECT_EQ(s0.dissipated_damping_J, 0.0);
  EXPECT_EQ(s0.dissipated_friction_J, 0.0);
  EXPECT_EQ(s0.dissipated_rolling_J, 0.0);
  EXPECT_DOUBLE_EQ(s0.potential_J, run.released_potential_J);
  // The column did collapse (spheres: to rest; Voronoi: 15 ms of it, dissipated 0.16 of the largest KE).
  EXPECT_GT(dissipated, (model == GrainShape::kSphere ? 1.0 : 0.05) * max_ke);
  EXPECT_GT(s1.dissipated_friction_J, 0.0);
  EXPECT_GT(s1.dissipated_damping_J, 0.0);
  if (model == GrainShape::kSphere) {
    EXPECT_GT(s1.dissipated_rolling_J, 0.0);
  } else {
    EXPECT_EQ(s1.dissipated_rolling_J, 0.0);  // polyhedra have no rolling springs
  }
  EXPECT_LT(max_dev, 1e-2 * dissipated);
  EXPECT_GT(s1.front_radius_m, s0.front_radius_m);

  // Series: t = 0, every interval, and the end.
  const std::size_t on_grid =
      static_cast<std::size_t>(std::floor(run.end_time_s / rec.series_interval_s + 1e-9)) + 1;
  EXPECT_TRUE(r.series.size() == on_grid || r.series.size() == on_grid + 1)
      << r.series.size() << " " << on_grid;
  EXPECT_EQ(s0.t_s, 0.0);
  EXPECT_DOUBLE_EQ(s1.t_s, run.end_time_s);
  for (std::size_t k = 1; k + 1 < r.series.size(); ++k) {
    const double want = static_cast<double>(k) * rec.series_interval_s;
    EXPECT_GE(r.series[k].t_s, want - 1e-9 * dt);
    EXPECT_LT(r.series[k].t_s, want + dt);
  }
  // Snapshots: 0, 0.005, 0.01 (sorted), then the final state.
  ASSERT_EQ(r.snapshots.size(), 4u);
  const double want_snap[3] = {0.0, 0.005, 0.01};
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(r.snapshots[k].t_s, want_snap[k] - 1e-9 * dt);
    EXPECT_LT(r.snapshots[k].t_s, want_snap[k] + dt);
  }
  EXPECT_DOUBLE_EQ(r.snapshots[3].t_s, run.end_time_s);
  const int n = run.scene.world.size();
  for (const GrainSnapshot& g : r.snapshots) {
    EXPECT_EQ(static_cast<int>(g.x.size()), n);
    EXPECT_EQ(static_cast<int>(g.q.size()), n);
    EXPECT_EQ(static_cast<int>(g.v.size()), n);
    EXPECT_EQ(static_cast<int>(g.omega.size()), n);
  }
  EXPECT_EQ(r.snapshots[3].x[0], run.scene.world.x[0]);
  EXPECT_EQ(r.snapshots[3].v[0], run.scene.world.v[0]);
  // Contacts and correlation at the first step at or after their times.
  ASSERT_TRUE(r.contacts.has_value());
  EXPECT_GE(r.contacts->t_s, rec.contact_snapshot_s - 1e-9 * dt);
  EXPECT_LT(r.contacts->t_s, rec.contact_snapshot_s + dt);
  EXPECT_GT(r.contacts->contacts.size(), 0u);
  EXPECT_EQ(static_cast<int>(r.contacts->x.size()), n);
  bool floor_seen = false;
  for (const ContactRecord& c : r.contacts->contacts) {
    EXPECT_GT(c.overlap_m, 0.0);
    EXPECT_TRUE(c.j == kContactFloor || (c.j > c.i && c.j < n)) << c.i << " " << c.j;
    floor_seen |= c.j == kContactFloor;
  }
  EXPECT_TRUE(floor_seen);
  ASSERT_TRUE(r.correlation.has_value());
  EXPECT_GE(r.correlation->t_s, rec.correlation_time_s - 1e-9 * dt);
  EXPECT_LT(r.correlation->t_s, rec.correlation_time_s + dt);
  EXPECT_EQ(static_cast<int>(r.correlation->v.size()), n);

  // Recording changes nothing in the run, and a run that asks for nothing records nothing.
  EXPECT_EQ(plain.steps, run.steps);
  EXPECT_TRUE(sameBits(plain.scene.world, run.scene.world)) << what;
  EXPECT_TRUE(plain.record.series.empty());
  EXPECT_TRUE(plain.record.snapshots.empty());
  EXPECT_FALSE(plain.record.contacts.has_value());
  EXPECT_FALSE(plain.record.correlation.has_value());
}

TEST(RunRecord, SphereColumnToRestBudgetClosesAndRecordsMatchTheRequest) {
  checkColumnRecord(GrainShape::kSphere, "sphere column");
}

TEST(RunRecord, VoronoiColumnBudgetClosesAndRecordsMatchTheRequest) {
  checkColumnRecord(GrainShape::kSpheroPolyhedron, "Voronoi column");
}

// Times after the end of the run give no record (and no empty one).
TEST(RunRecord, TimesBeyondTheRunAreAbsent) {
  ColumnDef def = smallColumn(GrainShape::kSphere);
  def.t_max_s = 0.002;
  RecordDef rec;
  rec.snapshot_times_s = {0.001, 0.5};
  rec.contact_snapshot_s = 0.5;
  rec.correlation_time_s = 0.5;
  const ColumnRun run = runColumn(def, {}, 1.0, rec);
  ASSERT_EQ(run.status, RunStatus::kTimeLimit) << run.message;
  EXPECT_EQ(run.record.snapshots.size(), 1u);
  EXPECT_TRUE(run.record.series.empty());
  EXPECT_FALSE(run.record.contacts.has_value());
  EXPECT_FALSE(run.record.correlation.has_value());
}

// The contact snapshot of grains at rest: the forces on each grain (from the floor and the other
// grains, each pair once, with i's force from j) sum to its weight.
void expectWeightCarried(ColumnScene scene, double t_contacts, const char* what) {
  ColumnDef def;
  def.H_i_m = 0.002;  // only sets when the stop rule is armed
  def.t_max_s = 0.02;
  RecordDef rec;
  rec.contact_snapshot_s = t_contacts;
  const ColumnRun run = runScene(std::move(scene), def, {}, 1.0, rec);
  ASSERT_NE(run.status, RunStatus::kFailed) << run.message;
  ASSERT_TRUE(run.record.contacts.has_value()) << what;
  const ContactSnapshot& cs = *run.record.contacts;
  const World& w = run.scene.world;
  std::vector<Vec3> sum(w.size(), Vec3::Zero());
  for (const ContactRecord& c : cs.contacts) {
    sum[c.i] += c.force;
    if (c.j >= 0) sum[c.j] -= c.force;
  }
  for (int i = 0; i < w.size(); ++i) {
    const double mg = w.mass[i] * kGravity;
    std::printf(
        "[measured] %s at t = %.3e s, grain %d: %zu contacts, sum of forces (%.3e, %.3e, %.9e) N, m g = "
        "%.9e N\n",
        what, cs.t_s, i, cs.contacts.size(), sum[i].x(), sum[i].y(), sum[i].z(), mg);
    EXPECT_NEAR(sum[i].z(), mg, 1e-6 * mg) << what << " grain " << i;
    EXPECT_NEAR(sum[i].x(), 0.0, 1e-9 * mg);
    EXPECT_NEAR(sum[i].y(), 0.0, 1e-9 * mg);
  }
}

TEST(RunRecord, ContactForcesOfARestingCubeCarryItsWeight) {
  ColumnScene scene;
  scene.world.shape = GrainShape::kSpheroPolyhedron;
  addRestingCube(scene.world);
  scene.params = params(scene.world.mass[0], material(0.1, 0.4));
  scene.params.track_energy = false;
  expectWeightCarried(scene, 0.0, "cube on the floor, at release");
  expectWeightCarried(scene, 0.01, "cube on the floor");
}

TEST(RunRecord, ContactForcesOfStackedSpheresCarryTheirWeight) {
  ColumnScene scene;
  World& w = scene.world;
  w.shape = GrainShape::kSphere;
  const double r = 0.5 * kD;
  addSphereGrain(w, r, kRho, Vec3::Zero());
  addSphereGrain(w, r, kRho, Vec3::Zero());
  const double mg = w.mass[0] * kGravity;
  w.x[0] = Vec3(0, 0, r - 2.0 * mg / kKn);           // carries both
  w.x[1] = w.x[0] + Vec3(0, 0, 2.0 * r - mg / kKn);  // carries itself
  scene.params = params(w.mass[0], material(0.1, 0.4, 0.1));
  scene.params.track_energy = false;
  expectWeightCarried(scene, 0.01, "two stacked spheres");
}

}  // namespace
}  // namespace runout::engine
