// The patch law in the solver (engine/src/contact/patch_contacts.cpp, docs/patch-contacts.md): a tilted face
// on the floor gets the closed-form restoring torque of its patch, a tilted face on another grain a
// restoring torque, every grain pair's forces are equal and opposite with the angular momentum kept, and the
// aligned-face cubic lattice closes its energy budget to 0.1 % of the energy it releases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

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

ContactMaterial material(double mu) {
  ContactMaterial m;
  m.k_n = kKn;
  m.k_t = 0.5 * kKn;
  m.zeta = dampingRatioForRestitution(0.5);
  m.mu = mu;
  return m;
}

SolverParams patchParams(double dt, bool floor) {
  SolverParams p;
  p.contact_model = ContactModel::kPatch;
  p.dt_s = dt;
  p.gravity = Vec3::Zero();
  p.floor = floor;
  p.grain_grain = material(0.4);
  p.grain_floor = material(0.4);
  p.grain_tube = material(0.4);
  return p;
}

struct Cube {
  double h, r_s, mass, volume;
  Vec3 inertia;
};

Cube cube() {
  Cube c;
  c.h = 0.5 * kD / 1.1;
  c.r_s = 0.1 * c.h;
  boxMass(Vec3::Constant(c.h), c.r_s, kRho, c.mass, c.inertia, c.volume);
  return c;
}

// A sphero-cube turned by theta about x and pressed into the floor so that its bottom face's centre has
// overlap delta_c. The patch is the whole face (the overlap stays positive over it), projected onto the
// floor: a rectangle s x s cos(theta), s = 2 h. With delta(p) = r_s - gap, its gradient along y is
// -tan(theta), so the patch's own moment about its centroid is k_n grad(delta) S_yy =
// -k_n tan(theta) (s cos(theta))^2 / 12 (docs/patch-contacts.md 2-3), and the normal force k_n delta_c at the
// centroid adds its lever about the grain's centre: tau_x = r_y k_n delta_c - k_n s^2 sin cos / 12.
TEST(PatchFloor, TiltedFaceGetsTheClosedFormRestoringTorque) {
  const Cube c = cube();
  for (const double theta_deg : {0.5, 1.0, 2.0}) {
    const double theta = theta_deg * kPi / 180.0;
    const Quat q(Eigen::AngleAxisd(theta, Vec3::UnitX()));
    const double delta_c = 0.5 * c.r_s;  // deep enough that the whole face overlaps (2 deg: 0.35 r_s)
    // Bottom face centre at R (0, 0, -h) from the grain centre; put it at height r_s - delta_c.
    const Vec3 fc = q * Vec3(0, 0, -c.h);
    World w;
    w.shape = GrainShape::kSpheroPolyhedron;
    addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia,
                 Vec3(0, 0, c.r_s - delta_c - fc.z()), q, c.volume);
    Solver solver(w, patchParams(1e-6, true));
    solver.primeForces();
    ASSERT_FALSE(solver.failure().failed) << solver.failure().message;
    const double s = 2.0 * c.h;
    const Vec3 lever = fc + Vec3(0, 0, -0.5 * delta_c - (c.r_s - delta_c)) - Vec3::Zero();  // to the point
    const double tau_expected =
        lever.y() * kKn * delta_c - kKn * s * s * std::sin(theta) * std::cos(theta) / 12.0;
    std::printf(
        "[measured] cube tilted %.1f deg on the floor: F_z = %.6e N (k_n delta_c = %.6e), tau_x = %.6e N m "
        "(closed form %.6e), restoring: %s\n",
        theta_deg, w.force[0].z(), kKn * delta_c, w.torque[0].x(), tau_expected,
        w.torque[0].x() < 0.0 ? "yes" : "no");
    EXPECT_NEAR(w.force[0].z(), kKn * delta_c, 1e-9 * kKn * delta_c);
    EXPECT_NEAR(w.torque[0].x(), tau_expected, 1e-6 * std::abs(tau_expected));
    EXPECT_LT(w.torque[0].x(), 0.0);  // opposes the tilt
  }
}

// A sphero-cube tilted by theta about x with only a strip of its bottom face in the floor: the overlap
// falls linearly from h at the lowest edge to 0 inside the face (the no-tension clip cuts the patch along the
// line delta = 0). The patch's elastic energy is U = (k_n / 2A) int delta^2 dA = k_n h^2 / 6 over the strip,
// and the force and torque the law applies must be its gradient (docs/patch-contacts.md 11): F_z = -dU/dz
// = k_n h / 3 and tau_x = -dU/dtheta, measured here by central differences of the solver's own elastic
// energy. Without the zero-line pull the four springs gave the strip's mean k_n h / 2, 1.5 times the
// gradient: a face that lifts off by tilting got back more than it stored (Voronoi columns gained 2 % of
// their released energy, and their front grains ran further).
TEST(PatchFloor, StripPatchForceIsTheGradientOfItsEnergy) {
  const Cube c = cube();
  const double s = 2.0 * c.h;
  for (const double theta_deg : {0.5, 2.0}) {  // full patch weight (blend from 2.5 deg, section 4)
    const double theta0 = theta_deg * kPi / 180.0;
    const double h = 0.3 * s * std::sin(theta0);  // overlap at the lowest edge: a strip of 30 % of the face
    // Grain with tilt theta and its lowest bottom edge at overlap h + dz (dz > 0: deeper).
    auto state = [&](double theta, double dz, Vec3& f, Vec3& t) {
      const Quat q(Eigen::AngleAxisd(theta, Vec3::UnitX()));
      double zmin = 1e9;
      for (const double y : {-c.h, c.h}) zmin = std::min(zmin, (q * Vec3(0, y, -c.h)).z());
      World w;
      w.shape = GrainShape::kSpheroPolyhedron;
      addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia,
                   Vec3(0, 0, c.r_s - h - dz - zmin), q, c.volume);
      SolverParams p = patchParams(1e-6, true);
      p.track_energy = true;
      Solver solver(w, p);
      solver.primeForces();
      EXPECT_FALSE(solver.failure().failed) << solver.failure().message;
      solver.startEnergyAccount();
      f = w.force[0], t = w.torque[0];
      return solver.energyBudget().elastic_normal;
    };
    Vec3 f, t, fu, tu;
    state(theta0, 0.0, f, t);
    const double dz = 1e-3 * h, dth = 1e-4 * theta0;
    const double dU_dz = (state(theta0, 0.5 * dz, fu, tu) - state(theta0, -0.5 * dz, fu, tu)) / dz;
    // Turning about x through the grain's centre with the lowest edge kept at depth h would mix in dz;
    // the pose is rebuilt at the same centre instead (the lowest edge moves with the turn).
    auto turned = [&](double theta) {
      const Quat q0(Eigen::AngleAxisd(theta0, Vec3::UnitX()));
      double zmin0 = 1e9;
      for (const double y : {-c.h, c.h}) zmin0 = std::min(zmin0, (q0 * Vec3(0, y, -c.h)).z());
      const Vec3 x(0, 0, c.r_s - h - zmin0);
      World w;
      w.shape = GrainShape::kSpheroPolyhedron;
      addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia, x,
                   Quat(Eigen::AngleAxisd(theta, Vec3::UnitX())), c.volume);
      SolverParams p = patchParams(1e-6, true);
      p.track_energy = true;
      Solver solver(w, p);
      solver.primeForces();
      solver.startEnergyAccount();
      return solver.energyBudget().elastic_normal;
    };
    const double dU_dth = (turned(theta0 + 0.5 * dth) - turned(theta0 - 0.5 * dth)) / dth;
    const double U = state(theta0, 0.0, fu, tu);
    std::printf(
        "[measured] strip patch, tilt %.1f deg, edge overlap %.3e m: U = %.6e J (k_n h^2 / 6 = %.6e), F_z = "
        "%.6e N against -dU/dz = %.6e N (k_n h / 3 = %.6e), tau_x = %.6e N m against -dU/dtheta = %.6e N m\n",
        theta_deg, h, U, kKn * h * h / 6.0, f.z(), dU_dz, kKn * h / 3.0, t.x(), -dU_dth);
    EXPECT_NEAR(U, kKn * h * h / 6.0, 1e-6 * kKn * h * h);
    EXPECT_NEAR(f.z(), dU_dz, 1e-4 * std::abs(dU_dz));  // dU/dz with z = depth: the upward force
    EXPECT_NEAR(t.x(), -dU_dth, 1e-4 * std::abs(dU_dth));
  }
}

// A sphero-cube face-down on the floor under gravity, spun about the vertical at omega_0. The centroid's
// tangential spring sees no velocity (the centroid is on the spin axis), so only the twist spring resists
// (law::patchTwist, docs/patch-contacts.md 7a): once it reaches its cap mu sum_i F_n,i |r_i| the cube
// decelerates at alpha = mu m g (s / sqrt 6) / I_z (the four points of a square of side s lie s / sqrt 6
// from its centre, each carrying m g / 4) and stops after omega_0^2 / (2 alpha) of turn, then stays put.
// Without the twist spring it spins on for ever. The kinetic energy goes to friction: the budget closes.
TEST(PatchFloor, SpinningFaceDownCubeStopsAtTheTwistFrictionRate) {
  const Cube c = cube();
  const double mu = 0.4, omega0 = 50.0, g = kGravity;
  const double s = 2.0 * c.h;
  const double alpha = mu * c.mass * g * (s / std::sqrt(6.0)) / c.inertia.z();
  const double t_stop = omega0 / alpha, turn_expected = 0.5 * omega0 * omega0 / alpha;
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  const double delta = c.mass * g / kKn;  // resting overlap
  addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia, Vec3(0, 0, c.h + c.r_s - delta),
               Quat::Identity(), c.volume);
  w.L[0] = Vec3(0, 0, c.inertia.z() * omega0);
  SolverParams p = patchParams(0.02 * std::sqrt(c.mass / kKn), true);
  p.gravity = Vec3(0, 0, -g);
  p.grain_floor = material(mu);
  p.track_energy = true;
  Solver solver(w, p);
  solver.startEnergyAccount();
  const double total0 = solver.energyBudget().total();
  const double ke0 = 0.5 * c.inertia.z() * omega0 * omega0;
  // Fit omega_z(t) over the middle of the sliding phase (away from the spring's rise and the stop).
  double st = 0, so = 0, stt = 0, sto = 0;
  int n = 0;
  double turn = 0.0;
  const int steps = static_cast<int>(1.5 * t_stop / p.dt_s);
  for (int k = 0; k < steps; ++k) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    const double t = solver.time(), om = w.omega[0].z();
    turn += om * p.dt_s;
    if (t > 0.2 * t_stop && t < 0.8 * t_stop) st += t, so += om, stt += t * t, sto += t * om, ++n;
  }
  const double slope = (n * sto - st * so) / (n * stt - st * st);
  // After the stop the twist spring holds the cube: it is left at its cap, so the cube swings elastically
  // about its rest angle by at most cap / k_twist either way (the spring, like the centroid's, has no
  // dashpot: docs/patch-contacts.md 7a), with k_twist = k_t s^2 / 6 and cap = mu m g s / sqrt 6.
  const double swing = mu * c.mass * g * (s / std::sqrt(6.0)) / (p.grain_floor.k_t * s * s / 6.0);
  const double omega_end = w.omega[0].z();
  double lo = turn, hi = turn;
  for (int k = 0; k < steps; ++k) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    turn += w.omega[0].z() * p.dt_s;
    lo = std::min(lo, turn), hi = std::max(hi, turn);
  }
  const EnergyBudget b = solver.energyBudget();
  const double closure = std::abs(b.total() - total0);
  std::printf(
      "[measured] cube spun at %.0f rad/s face-down: d omega / dt = %.2f rad/s^2 (closed form %.2f, %+.3f "
      "%%), "
      "turn %.5f rad (closed form %.5f, %+.3f %%), then swings over %.2e rad (bound 2 cap / k_twist = %.2e), "
      "|omega| %.2e rad/s at 1.5 t_stop, friction dissipated %.4e J of %.4e J, budget closure %.1e of it\n",
      omega0, slope, -alpha, 100.0 * (-slope / alpha - 1.0), lo, turn_expected,
      100.0 * (lo / turn_expected - 1.0), hi - lo, 2.0 * swing, std::abs(omega_end), b.dissipated_friction,
      ke0, closure / ke0);
  EXPECT_NEAR(-slope, alpha, 0.02 * alpha);
  EXPECT_NEAR(lo, turn_expected, 0.02 * turn_expected);
  EXPECT_LE(hi - lo, 2.0 * swing * 1.02);
  EXPECT_LT(std::abs(omega_end), 0.02 * omega0);
  EXPECT_NEAR(b.dissipated_friction, ke0, 0.01 * ke0);
  EXPECT_LT(closure, 1e-3 * ke0);
}

// Two cubes face to face, the upper turned by theta about x: the pair's torque on the upper cube opposes
// its tilt (about its own centre) and the lower cube gets the opposite force; the total angular momentum
// change x_a x f_a + t_a + x_b x f_b + t_b vanishes.
TEST(PatchPair, TiltedFaceGivesRestoringTorqueAndEqualOppositeForces) {
  const Cube c = cube();
  for (const double theta_deg : {0.5, 2.0, 4.0}) {
    const double theta = theta_deg * kPi / 180.0;
    const Quat q(Eigen::AngleAxisd(theta, Vec3::UnitX()));
    World w;
    w.shape = GrainShape::kSpheroPolyhedron;
    const Vec3 xa(0, 0, 0.01);
    addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia, xa, Quat::Identity(), c.volume);
    // Upper cube: bottom face centre 2 r_s - 0.02 r_s above the lower's top face centre.
    const Vec3 fc = q * Vec3(0, 0, -c.h);
    const Vec3 xb = xa + Vec3(0, 0, c.h + 1.98 * c.r_s) - fc;
    addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia, xb, q, c.volume);
    Solver solver(w, patchParams(1e-6, false));
    solver.primeForces();
    ASSERT_FALSE(solver.failure().failed) << solver.failure().message;
    const Vec3 dL = xa.cross(w.force[0]) + w.torque[0] + xb.cross(w.force[1]) + w.torque[1];
    const double scale = w.force[1].norm() * kD;
    std::printf(
        "[measured] upper cube tilted %.1f deg: F_b = (%.3e, %.3e, %.3e) N, tau_b,x = %.4e N m, "
        "|F_a + F_b| = %.1e N, |dL| / (F d) = %.1e, %lld points\n",
        theta_deg, w.force[1].x(), w.force[1].y(), w.force[1].z(), w.torque[1].x(),
        (w.force[0] + w.force[1]).norm(), dL.norm() / scale,
        static_cast<long long>(solver.stats().max_springs_per_pair));
    EXPECT_GT(w.force[1].z(), 0.0);
    EXPECT_LT(w.torque[1].x(), 0.0);                   // opposes the upper cube's tilt
    EXPECT_EQ((w.force[0] + w.force[1]).norm(), 0.0);  // bitwise opposite: f_a = -f_b
    EXPECT_LT(dL.norm(), 1e-12 * scale);
  }
}

// A sliding, spinning contact (friction at its cap) keeps forces equal and opposite and the angular momentum
// balance at every step, through patch and blended manifolds.
TEST(PatchPair, SlidingSpinningContactIsEqualAndOpposite) {
  const Cube c = cube();
  World w;
  w.shape = GrainShape::kSpheroPolyhedron;
  addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia, Vec3(0, 0, 0.01), Quat::Identity(),
               c.volume);
  const Quat q(Eigen::AngleAxisd(0.03, Vec3(1, 1, 0).normalized()));
  const Vec3 fc = q * Vec3(0, 0, -c.h);
  addPolyGrain(w, boxCore(Vec3::Constant(c.h)), c.r_s, c.mass, c.inertia,
               Vec3(0, 0, 0.01 + c.h + 1.95 * c.r_s) - fc, q, c.volume);
  w.v[1] = Vec3(0.02, 0.01, -0.01);
  w.L[1] = c.inertia.x() * Vec3(3.0, -2.0, 5.0);
  Solver solver(w, patchParams(0.02 * std::sqrt(c.mass / kKn), false));
  double worst = 0.0;
  int touching = 0;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(solver.step()) << solver.failure().message;
    if (w.force[0].norm() == 0.0) continue;
    ++touching;
    EXPECT_EQ((w.force[0] + w.force[1]).norm(), 0.0) << "step " << k;
    const Vec3 dL = w.x[0].cross(w.force[0]) + w.torque[0] + w.x[1].cross(w.force[1]) + w.torque[1];
    worst = std::max(worst, dL.norm() / (w.force[1].norm() * kD));
  }
  std::printf("[measured] sliding spinning pair: %d steps touching, worst |dL| / (F d) = %.1e\n", touching,
              worst);
  EXPECT_GT(touching, 10);
  EXPECT_LT(worst, 1e-12);
}

// The cubic lattice (regularity 1: every neighbour pair face to face) released from its tube: under the
// feature sum its budget total gained 8 % of the released energy in 20 ms (docs/engine.md 12); under the
// patch law it must stay within 0.1 % of it.
TEST(PatchColumn, AlignedFaceLatticeClosesItsEnergyBudget) {
  ColumnDef def;
  def.model = GrainShape::kSpheroPolyhedron;
  def.contact_model = ContactModel::kPatch;
  def.d_m = kD;
  def.R_i_m = 2.0 * kD;
  def.H_i_m = 4.0 * kD;
  def.regularity = 1.0;
  def.kept_fraction = 0.9;
  def.sphero_radius_m = 0.05 * kD;
  def.skin_m = 0.05 * kD;
  def.t_max_s = 0.1;
  RecordDef rec;
  rec.series_interval_s = 0.001;
  const ColumnRun run = runColumn(def, {}, 1.0, rec);
  ASSERT_NE(run.status, RunStatus::kFailed) << run.message;
  const auto& s = run.record.series;
  ASSERT_GE(s.size(), 3u);
  auto total = [](const SeriesSample& x) {
    return x.ke_trans_J + x.ke_rot_J + x.potential_J + x.elastic_J + x.dissipated_damping_J +
           x.dissipated_friction_J + x.dissipated_rolling_J;
  };
  const double e0 = total(s.front());
  double released = 0.0, worst = 0.0;
  for (const SeriesSample& x : s) {
    released = std::max(released, s.front().potential_J - x.potential_J);
    worst = std::max(worst, std::abs(total(x) - e0));
  }
  std::printf(
      "[measured] patch cubic lattice: %d grains, %zu samples to t = %.3f s (%s), released %.3e J, "
      "max |budget - budget(0)| = %.3e J = %.4f %% of it\n",
      run.scene.world.size(), s.size(), run.end_time_s, runStatusName(run.status), released, worst,
      100.0 * worst / released);
  ASSERT_GT(released, 0.0);
  EXPECT_LT(worst, 1e-3 * released);
}

// The patch step writes only its own pair's slot, face cache and energy, and its own grain's centres: a
// jittered column released from its tube ends bitwise the same on 1 and 2 threads.
TEST(PatchColumn, SameBitsOnAnyThreadCount) {
  std::vector<Vec3> x_ref;
  for (const int threads : {1, 2}) {
    ColumnDef def;
    def.model = GrainShape::kSpheroPolyhedron;
    def.contact_model = ContactModel::kPatch;
    def.d_m = kD;
    def.R_i_m = 2.0 * kD;
    def.H_i_m = 3.0 * kD;
    def.sphero_radius_m = 0.05 * kD;
    def.skin_m = 0.05 * kD;
    def.threads = threads;
    ColumnScene scene = buildColumn(def);
    Solver solver(scene.world, scene.params);
    solver.removeTube();
    for (int k = 0; k < 2000; ++k) ASSERT_TRUE(solver.step()) << solver.failure().message;
    if (x_ref.empty()) {
      x_ref = scene.world.x;
      continue;
    }
    ASSERT_EQ(x_ref.size(), scene.world.x.size());
    for (std::size_t i = 0; i < x_ref.size(); ++i) EXPECT_EQ((x_ref[i] - scene.world.x[i]).norm(), 0.0) << i;
  }
}

// A Solver under the patch law frees the world's table edges and face normals (the patch law poses what it
// reads); a later solver under the feature sum on that world gets them back, equal to a fresh build's, and
// runs it to the same bits as the fresh world.
TEST(PatchColumn, WorldHeldByAPatchSolverRunsUnderTheFeatureSumAsBuilt) {
  ColumnDef def;
  def.model = GrainShape::kSpheroPolyhedron;
  def.contact_model = ContactModel::kPatch;
  def.d_m = kD;
  def.R_i_m = 2.0 * kD;
  def.H_i_m = 3.0 * kD;
  def.sphero_radius_m = 0.05 * kD;
  def.skin_m = 0.05 * kD;
  ColumnScene held = buildColumn(def);
  ColumnScene fresh = buildColumn(def);
  {
    Solver patch(held.world, held.params);
    ASSERT_FALSE(patch.failure().failed) << patch.failure().message;
    EXPECT_TRUE(held.world.shapes.edge.empty());
    EXPECT_TRUE(held.world.normal_world.empty());
    EXPECT_FALSE(held.world.keep_normal_world);
    EXPECT_EQ(held.world.shapes.edgeCount(), fresh.world.shapes.edgeCount());
  }
  held.params.contact_model = ContactModel::kFeatureSum;
  fresh.params.contact_model = ContactModel::kFeatureSum;
  Solver a(held.world, held.params);
  Solver b(fresh.world, fresh.params);
  ASSERT_EQ(held.world.shapes.edge, fresh.world.shapes.edge);
  ASSERT_EQ(held.world.normal_world.size(), fresh.world.normal_world.size());
  a.removeTube();
  b.removeTube();
  for (int k = 0; k < 300; ++k) {
    ASSERT_TRUE(a.step()) << a.failure().message;
    ASSERT_TRUE(b.step()) << b.failure().message;
  }
  for (int i = 0; i < held.world.size(); ++i)
    EXPECT_EQ((held.world.x[i] - fresh.world.x[i]).norm(), 0.0) << i;
}

}  // namespace
}  // namespace runout::engine
