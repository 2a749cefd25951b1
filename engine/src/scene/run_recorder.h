// RunRecorder: takes what a RecordDef asks for during runScene (engine/scene/record.h). The run calls
// it at release, after every step and at the end; between requested times a call is one comparison, and
// nothing is allocated or computed for a record that was not asked for.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "engine/scene/record.h"
#include "engine/world/solver.h"
#include "engine/world/world.h"

namespace runout::engine {

class RunRecorder {
 public:
  RunRecorder(const RecordDef& def, double dt_s);

  /// The series needs the solver's energy account (SolverParams::track_energy).
  bool wantsEnergy() const { return def_.series_interval_s > 0.0; }

  /// At release (t = 0): start the energy account, take the t = 0 records, arm a contact capture.
  void atRelease(Solver& solver, const World& w);

  /// After a step that ended at t_rel [s after release].
  void afterStep(Solver& solver, const World& w, double t_rel) {
    if (t_rel + eps_ >= next_event_) handle(solver, w, t_rel);
  }

  /// At the end of the run (`ok`: the state is valid, i.e. the run did not fail).
  void atEnd(Solver& solver, const World& w, double t_rel, bool ok);

  RunRecord take() { return std::move(record_); }

 private:
  static constexpr double kNever = std::numeric_limits<double>::infinity();
  void handle(Solver& solver, const World& w, double t_rel);
  void sample(const Solver& solver, const World& w, double t_rel);
  void armCapture(Solver& solver);
  void updateNextEvent();

  RecordDef def_;
  double dt_;
  double eps_;  ///< a time within eps of a requested one counts as reached (rounding of t) [s]
  RunRecord record_;
  std::vector<double> snap_times_;  ///< sorted
  std::size_t next_snap_ = 0;
  long long series_k_ = 0;  ///< samples taken on the grid k * interval
  double next_series_ = kNever;
  bool contacts_pending_ = false;  ///< contact snapshot requested and not yet taken
  bool capture_armed_ = false;     ///< the next force evaluation fills record_.contacts
  bool correlation_pending_ = false;
  double next_event_ = kNever;  ///< earliest time anything is due after a step
};

}  // namespace runout::engine
