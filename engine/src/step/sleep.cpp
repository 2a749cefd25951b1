#include "step/sleep.h"

namespace runout::engine {

void Sleep::init(const World& w, double speed_m_s, double time_s, const std::vector<double>& reach) {
  on_ = speed_m_s > 0.0;
  speed_m_s_ = speed_m_s;
  time_s_ = time_s;
  if (!on_) return;
  const int n = w.size();
  asleep_.assign(n, 0);
  wake_.assign(n, 0);
  still_s_.assign(n, 0.0);
  speed_.assign(n, 0.0);
  lever_.resize(n);
  for (int i = 0; i < n; ++i) lever_[i] = reach[i] + w.radius[i];
}

void Sleep::wakeAll() {
  if (!on_) return;
  for (std::size_t i = 0; i < asleep_.size(); ++i) {
    asleep_[i] = 0;
    wake_[i] = 0;
    still_s_[i] = 0.0;
  }
}

// Serial: cheap next to the contacts, and the kinetic energy it moves into the account is a sum whose
// order must not depend on threads.
std::int64_t Sleep::update(World& w, double dt, double* damping_work, std::int64_t& wakes) {
  const int n = w.size();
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
      w.force[i].setZero();
      w.torque[i].setZero();
      ++wakes;
      continue;
    }
    const double sp = w.v[i].norm() + w.omega[i].norm() * lever_[i];
    speed_[i] = sp;
    if (sp >= speed_m_s_) {
      still_s_[i] = 0.0;
      continue;
    }
    still_s_[i] += dt;
    if (still_s_[i] < time_s_) continue;
    asleep_[i] = 1;
    speed_[i] = 0.0;
    if (damping_work) *damping_work -= 0.5 * w.mass[i] * w.v[i].squaredNorm() + 0.5 * w.omega[i].dot(w.L[i]);
    w.v[i].setZero();
    w.L[i].setZero();
    w.omega[i].setZero();
    ++count;
  }
  return count;
}

}  // namespace runout::engine
