#include "engine/world/solver.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "engine/base/assert.h"

namespace runout::engine {
namespace {

using Clock = std::chrono::steady_clock;

class StageTimer {
 public:
  explicit StageTimer(double& acc) : acc_(acc), t0_(Clock::now()) {}
  ~StageTimer() { acc_ += std::chrono::duration<double>(Clock::now() - t0_).count(); }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double& acc_;
  Clock::time_point t0_;
};

// Exact rotation of the body frame about its own axis k by the angle h * pi_k / I_k (one DLM sub-step).
inline void rotateAboutBodyAxis(int k, double h, const Vec3& inertia, Vec3& pi, Quat& q) {
  const double th = h * pi[k] / inertia[k];
  const double c = std::cos(th);
  const double s = std::sin(th);
  const int a = (k + 1) % 3;
  const int b = (k + 2) % 3;
  const double pa = pi[a];
  const double pb = pi[b];
  pi[a] = c * pa + s * pb;
  pi[b] = -s * pa + c * pb;
  Vec3 axis = Vec3::Zero();
  axis[k] = std::sin(0.5 * th);
  q = q * Quat(std::cos(0.5 * th), axis.x(), axis.y(), axis.z());
}

}  // namespace

Solver::Solver(World& world, const SolverParams& params) : w_(world), params_(params) {
  const int n = w_.size();
  tube_ = params_.tube_radius_m > 0.0;
  zeta_gg_ = params_.grain_grain.zeta;
  zeta_gf_ = params_.grain_floor.zeta;
  zeta_gt_ = params_.grain_tube.zeta;
  w_.force.assign(n, Vec3::Zero());
  w_.torque.assign(n, Vec3::Zero());
  if (static_cast<int>(w_.omega.size()) != n) w_.omega.assign(n, Vec3::Zero());
  reach_.assign(n, 0.0);
  if (w_.shape == GrainShape::kSpheroPolyhedron) {
    const ShapeTable& s = w_.shapes;
    w_.vert_world.resize(s.vertCount());
    w_.normal_world.resize(s.faceCount());
    for (int i = 0; i < n; ++i) {
      for (int k = s.vert_begin[i]; k < s.vert_begin[i + 1]; ++k)
        reach_[i] = std::max(reach_[i], s.vert_body[k].norm());
    }
    floor_xi_.assign(s.vertCount(), Vec3::Zero());
    tube_xi_.assign(s.vertCount(), Vec3::Zero());
    floor_touch_.assign(s.vertCount(), 0);
    tube_touch_.assign(s.vertCount(), 0);
  } else {
    floor_xi_.assign(n, Vec3::Zero());
    tube_xi_.assign(n, Vec3::Zero());
    floor_roll_.assign(n, Vec3::Zero());
    tube_roll_.assign(n, Vec3::Zero());
    floor_touch_.assign(n, 0);
    tube_touch_.assign(n, 0);
  }
  if (params_.track_energy) {
    for (auto* a : {&e_fd_, &e_td_, &e_ft_, &e_tt_, &e_tr_}) a->assign(n, Vec3::Zero());
  }
  sleeping_ = params_.sleep_speed_m_s > 0.0;
  if (sleeping_) {
    asleep_.assign(n, 0);
    wake_.assign(n, 0);
    still_s_.assign(n, 0.0);
    speed_.assign(n, 0.0);
    lever_.resize(n);
    for (int i = 0; i < n; ++i) lever_[i] = reach_[i] + w_.radius[i];
  }
  updateWorldGeometry(w_);
  updateAngularVelocity(w_);
}

void Solver::wakeAll() {
  if (!sleeping_) return;
  for (int i = 0; i < w_.size(); ++i) {
    asleep_[i] = 0;
    wake_[i] = 0;
    still_s_[i] = 0.0;
  }
  stats_.asleep = 0;
  primed_ = false;  // the sleepers' forces were not evaluated in full
}

void Solver::updateSleep() {
  const int n = w_.size();
  const double dt = params_.dt_s;
  const double v_sleep = params_.sleep_speed_m_s;
  std::int64_t count = 0;
  for (int i = 0; i < n; ++i) {
    if (asleep_[i]) {
      if (!wake_[i]) {
        ++count;
        continue;
      }
      // Woken: it starts from rest. Its force this step missed the contacts with other sleepers, so
      // it is dropped: the next step's first half kick is zero and the full force comes after it.
      asleep_[i] = 0;
      wake_[i] = 0;
      still_s_[i] = 0.0;
      speed_[i] = 0.0;
      w_.force[i].setZero();
      w_.torque[i].setZero();
      ++stats_.wakes;
      continue;
    }
    const double sp = w_.v[i].norm() + w_.omega[i].norm() * lever_[i];
    speed_[i] = sp;
    if (sp >= v_sleep) {
      still_s_[i] = 0.0;
      continue;
    }
    still_s_[i] += dt;
    if (still_s_[i] < params_.sleep_time_s) continue;
    asleep_[i] = 1;
    speed_[i] = 0.0;
    if (account_) {  // the kinetic energy it still had leaves the system: count it as damping
      work_[0] -= 0.5 * w_.mass[i] * w_.v[i].squaredNorm() + 0.5 * w_.omega[i].dot(w_.L[i]);
    }
    w_.v[i].setZero();
    w_.L[i].setZero();
    w_.omega[i].setZero();
    ++count;
  }
  stats_.asleep = count;
  stats_.sleeping_grain_steps += count;
}

void Solver::removeTube() {
  wakeAll();  // a grain asleep against the tube would hang in the air
  tube_ = false;
  for (auto& x : tube_xi_) x.setZero();
  for (auto& x : tube_roll_) x.setZero();
  for (auto& x : tube_touch_) x = 0;
  primed_ = false;  // forces must be re-evaluated without the tube
}

double Solver::gnFor(const ContactMaterial& m, double m_eff, int springs) const {
  // Per-pair normalisation: s simultaneous feature springs of one grain pair act as one spring of
  // stiffness s k_n, whose critical damping is 2 sqrt(s k_n m_eff); each spring takes 1/s of it, so
  // the pair rebounds with the requested e whatever the number of touching features.
  return 2.0 * m.zeta * std::sqrt(m.k_n * m_eff / springs);
}

void Solver::fail(int grain, int other, const std::string& what, bool during_step) {
  if (failure_.failed) return;
  failure_.failed = true;
  failure_.step = stats_.steps + (during_step ? 1 : 0);
  failure_.grain = grain;
  failure_.other = other;
  std::ostringstream os;
  os << "step " << failure_.step << " (t = " << (during_step ? time_ + params_.dt_s : time_) << " s), grain "
     << grain;
  if (other >= 0) os << " and grain " << other;
  os << ": " << what;
  failure_.message = os.str();
}

void Solver::computeForces() {
  const int n = w_.size();
  {
    StageTimer t(stats_.stage_s[SolverStats::kExternal]);
    for (int i = 0; i < n; ++i) {
      w_.force[i] = w_.mass[i] * params_.gravity;
      w_.torque[i].setZero();
    }
    if (params_.track_energy) {
      for (auto* a : {&e_fd_, &e_td_, &e_ft_, &e_tt_, &e_tr_})
        for (Vec3& x : *a) x.setZero();
    }
    if (capture_) capture_->clear();
  }
  {
    StageTimer t(stats_.stage_s[SolverStats::kBroad]);
    if (need_rebuild_ || needsRebuild()) rebuildLists();
  }
  {
    StageTimer t(stats_.stage_s[SolverStats::kContacts]);
    grainContacts();
  }
  {
    StageTimer t(stats_.stage_s[SolverStats::kWalls]);
    wallContacts();
  }
  capture_ = nullptr;
  primed_ = true;
}

void Solver::primeForces() {
  if (!primed_ && !failure_.failed) computeForces();
}

std::array<double, 3> Solver::dissipativePower() const {
  std::array<double, 3> p{};
  if (e_fd_.empty()) return p;  // not tracking
  for (int i = 0; i < w_.size(); ++i) {
    const Vec3& v = w_.v[i];
    const Vec3& om = w_.omega[i];
    p[0] += e_fd_[i].dot(v) + e_td_[i].dot(om);
    p[1] += e_ft_[i].dot(v) + e_tt_[i].dot(om);
    p[2] += e_tr_[i].dot(om);
  }
  return p;
}

void Solver::startEnergyAccount() {
  RUNOUT_ASSERT(params_.track_energy);
  primeForces();
  power_first_ = dissipativePower();
  power_last_ = power_first_;
  work_ = {};
  const std::array<double, 3> el = elasticParts();
  elastic_t0_ = el[1];
  elastic_r0_ = el[2];
  account_ = true;
}

EnergyBudget Solver::energyBudget() const {
  RUNOUT_ASSERT(params_.track_energy && account_);
  EnergyBudget b;
  const KineticEnergy ke = kineticEnergy(w_);
  b.ke_trans = ke.translational;
  b.ke_rot = ke.rotational;
  for (int i = 0; i < w_.size(); ++i) b.potential -= w_.mass[i] * params_.gravity.dot(w_.x[i]);
  const std::array<double, 3> el = elasticParts();
  b.elastic_normal = el[0];
  b.elastic_tangential = el[1];
  b.elastic_rolling = el[2];
  // The work of a force evaluated at step k over the two half kicks it enters is dt F_k . v_k to
  // O(dt^3) (v_k, the full-step velocity, is the mean of the two half-step velocities), so the sum
  // over steps is the trapezoidal rule on the power; the end terms make it exactly that.
  const double h = 0.5 * params_.dt_s;
  std::array<double, 3> work{};
  for (int c = 0; c < 3; ++c) work[c] = work_[c] + h * (power_first_[c] - power_last_[c]);
  b.dissipated_damping = -work[0];
  b.dissipated_friction = -work[1] - (b.elastic_tangential - elastic_t0_);
  b.dissipated_rolling = -work[2] - (b.elastic_rolling - elastic_r0_);
  return b;
}

bool Solver::step() {
  if (failure_.failed) return false;
  if (!primed_) computeForces();
  {
    StageTimer t(stats_.stage_s[SolverStats::kIntegrate]);
    integrateFirstHalf();
  }
  computeForces();
  {
    StageTimer t(stats_.stage_s[SolverStats::kIntegrate]);
    integrateSecondHalf();
    if (sleeping_) updateSleep();
    if (account_) {
      power_last_ = dissipativePower();
      for (int c = 0; c < 3; ++c) work_[c] += params_.dt_s * power_last_[c];
    }
  }
  time_ += params_.dt_s;
  ++stats_.steps;
  {
    StageTimer t(stats_.stage_s[SolverStats::kChecks]);
    if ((stats_.steps & 15) == 0 || failure_.failed) checks();
  }
  return !failure_.failed;
}

void Solver::integrateFirstHalf() {
  const int n = w_.size();
  const double dt = params_.dt_s;
  const double h = 0.5 * dt;
  const std::uint8_t* asleep = sleeping_ ? asleep_.data() : nullptr;
  for (int i = 0; i < n; ++i) {
    if (asleep && asleep[i]) continue;
    w_.v[i] += h * w_.inv_mass[i] * w_.force[i];
    w_.x[i] += dt * w_.v[i];
    w_.L[i] += h * w_.torque[i];
  }
  if (w_.shape == GrainShape::kSpheroPolyhedron) {
    for (int i = 0; i < n; ++i) {
      if (asleep && asleep[i]) continue;
      Quat q = w_.q[i];
      Vec3 pi = q.conjugate() * w_.L[i];
      const Vec3& inertia = w_.inertia[i];
      rotateAboutBodyAxis(0, h, inertia, pi, q);
      rotateAboutBodyAxis(1, h, inertia, pi, q);
      rotateAboutBodyAxis(2, dt, inertia, pi, q);
      rotateAboutBodyAxis(1, h, inertia, pi, q);
      rotateAboutBodyAxis(0, h, inertia, pi, q);
      q.normalize();
      w_.q[i] = q;
    }
    updateWorldGeometry(w_);
  }
  updateAngularVelocity(w_);
}

void Solver::integrateSecondHalf() {
  const int n = w_.size();
  const double h = 0.5 * params_.dt_s;
  const std::uint8_t* asleep = sleeping_ ? asleep_.data() : nullptr;
  for (int i = 0; i < n; ++i) {
    if (asleep && asleep[i]) continue;
    w_.v[i] += h * w_.inv_mass[i] * w_.force[i];
    w_.L[i] += h * w_.torque[i];
  }
  updateAngularVelocity(w_);
}

bool Solver::checks() {
  const int n = w_.size();
  for (int i = 0; i < n; ++i) {
    if (!w_.x[i].allFinite() || !w_.v[i].allFinite() || !w_.L[i].allFinite()) {
      fail(i, -1,
           "position or velocity is not finite (time step too large or stiffness too high for "
           "the lightest grain; lower dt_safety or k_n_N_m)",
           false);
      return false;
    }
    if (params_.floor && w_.x[i].z() < -params_.floor_escape_m) {
      fail(i, -1, "fell through the floor (tunnelling: the time step is too large for the impact speed)",
           false);
      return false;
    }
  }
  return true;
}

bool Solver::needsRebuild() {
  // Largest displacement of any core vertex since the last rebuild is at most |dx| + 2 reach |q - q0|
  // (chord of the rotation; see docs/engine.md). Rebuild once it could exceed half the skin.
  const double half = 0.5 * params_.skin_m;
  const int n = w_.size();
  if (w_.shape == GrainShape::kSphere) {
    const double half2 = half * half;
    for (int i = 0; i < n; ++i)
      if ((w_.x[i] - x_ref_[i]).squaredNorm() > half2) return true;
    return false;
  }
  bool rebuild = false;
  dx_.resize(n);
  rot_.resize(n);
  for (int i = 0; i < n; ++i) {
    dx_[i] = w_.x[i] - x_ref_[i];
    const Quat& a = w_.q[i];
    const Quat& b = q_ref_[i];
    const double sign = a.dot(b) < 0.0 ? -1.0 : 1.0;
    const double dq2 = (a.coeffs() - sign * b.coeffs()).squaredNorm();
    rot_[i] = 2.0 * reach_[i] * std::sqrt(dq2);
    rebuild |= dx_[i].norm() + rot_[i] > half;
  }
  return rebuild;
}

}  // namespace runout::engine
