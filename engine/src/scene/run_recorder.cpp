#include "run_recorder.h"

#include <algorithm>
#include <cmath>

namespace runout::engine {
namespace {

GrainSnapshot grainSnapshot(const World& w, double t_s) {
  GrainSnapshot s;
  s.t_s = t_s;
  s.x = w.x;
  s.q = w.q;
  s.v = w.v;
  s.omega = w.omega;
  return s;
}

}  // namespace

RunRecorder::RunRecorder(const RecordDef& def, double dt_s) : def_(def), dt_(dt_s), eps_(1e-6 * dt_s) {
  snap_times_ = def_.snapshot_times_s;
  std::sort(snap_times_.begin(), snap_times_.end());
  contacts_pending_ = def_.contact_snapshot_s >= 0.0;
  correlation_pending_ = def_.correlation_time_s >= 0.0;
}

void RunRecorder::updateNextEvent() {
  double t = next_series_;
  if (next_snap_ < snap_times_.size()) t = std::min(t, snap_times_[next_snap_]);
  if (correlation_pending_) t = std::min(t, def_.correlation_time_s);
  // A capture is armed one step ahead (it happens inside the step's force evaluation).
  if (contacts_pending_) t = std::min(t, capture_armed_ ? -kNever : def_.contact_snapshot_s - dt_);
  next_event_ = t;
}

void RunRecorder::armCapture(Solver& solver) {
  record_.contacts.emplace();
  solver.requestContactCapture(&record_.contacts->contacts);
  capture_armed_ = true;
}

void RunRecorder::sample(const Solver& solver, const World& w, double t_rel) {
  const EnergyBudget b = solver.energyBudget();
  SeriesSample s;
  s.t_s = t_rel;
  s.ke_trans_J = b.ke_trans;
  s.ke_rot_J = b.ke_rot;
  s.potential_J = b.potential;
  s.elastic_J = b.elastic();
  s.dissipated_damping_J = b.dissipated_damping;
  s.dissipated_friction_J = b.dissipated_friction;
  s.dissipated_rolling_J = b.dissipated_rolling;
  double r2 = 0.0;
  for (const Vec3& x : w.x) r2 = std::max(r2, x.x() * x.x() + x.y() * x.y());
  s.front_radius_m = std::sqrt(r2);
  s.active_contacts = solver.stats().active_contacts;
  record_.series.push_back(s);
}

void RunRecorder::atRelease(Solver& solver, const World& w) {
  if (contacts_pending_ && def_.contact_snapshot_s <= eps_) armCapture(solver);  // filled by the priming
  if (wantsEnergy()) {
    solver.startEnergyAccount();  // primes the forces
    next_series_ = 0.0;
  } else if (contacts_pending_) {
    // Evaluate the release forces now, so that a capture armed for the first step is not taken by
    // that step's priming evaluation (the step would do the same evaluation first).
    solver.primeForces();
  }
  if (capture_armed_) {
    record_.contacts->t_s = 0.0;
    record_.contacts->x = w.x;
    record_.contacts->q = w.q;
    capture_armed_ = false;
    contacts_pending_ = false;
  }
  handle(solver, w, 0.0);
}

void RunRecorder::handle(Solver& solver, const World& w, double t_rel) {
  if (capture_armed_) {  // the step that just ended evaluated the forces at t_rel
    record_.contacts->t_s = t_rel;
    record_.contacts->x = w.x;
    record_.contacts->q = w.q;
    capture_armed_ = false;
    contacts_pending_ = false;
  }
  if (next_series_ <= t_rel + eps_) {
    sample(solver, w, t_rel);
    // The next grid point after t_rel (several intervals may pass within one step).
    while (next_series_ <= t_rel + eps_)
      next_series_ = static_cast<double>(++series_k_) * def_.series_interval_s;
  }
  bool snap = false;
  while (next_snap_ < snap_times_.size() && snap_times_[next_snap_] <= t_rel + eps_) {
    ++next_snap_;
    snap = true;
  }
  if (snap) record_.snapshots.push_back(grainSnapshot(w, t_rel));
  if (correlation_pending_ && def_.correlation_time_s <= t_rel + eps_) {
    record_.correlation = grainSnapshot(w, t_rel);
    correlation_pending_ = false;
  }
  // Arm the capture when the next step ends at or after the requested time.
  if (contacts_pending_ && !capture_armed_ && t_rel + dt_ + eps_ >= def_.contact_snapshot_s)
    armCapture(solver);
  updateNextEvent();
}

void RunRecorder::atEnd(Solver& solver, const World& w, double t_rel, bool ok) {
  if (capture_armed_ || contacts_pending_) {  // the run ended before the contact time: no snapshot
    solver.requestContactCapture(nullptr);
    record_.contacts.reset();
    capture_armed_ = false;
    contacts_pending_ = false;
  }
  if (!ok) return;
  if (wantsEnergy() && (record_.series.empty() || record_.series.back().t_s < t_rel))
    sample(solver, w, t_rel);
  if (def_.final_snapshot) record_.snapshots.push_back(grainSnapshot(w, t_rel));
}

}  // namespace runout::engine
