// The progress line of `runout watch`: on a terminal a bar redrawn in place on stderr (a carriage return and
// an ANSI erase-line), otherwise one plain line per change. Debian 12 has no progress-bar library
// (libindicators is missing), and a bar is 40 lines. render* are pure and unit-tested.
#pragma once

#include <cstdio>
#include <string>

#include "proto/messages.h"

namespace runout::client {

/// "settling 35.0 % eta 12.3 s (steps)": the phase, its fraction, ETA and estimate (PROTOCOL.md 5.11);
/// "" when the record has no phase (an older server, a job not running).
std::string renderPhase(const proto::Progress& progress);

/// "[#########...........]  42.0 %  RUNNING  t = 0.155 s  KE = 4.20e-04 J  eta 48.5 s" for `job`,
/// with a bar `bar_width` cells wide (fraction clamped to [0, 1]). With a phase the bar is the phase's
/// fraction: "[###.......] RUNNING  settling 35.0 % eta 12.3 s (steps)  | run 10.2 %  t = 0 s  ...".
std::string renderProgressBar(const proto::JobStatus& job, int bar_width);

/// "j-000042 RUNNING fraction=0.310 time_s=0.155 kinetic_energy_J=4.2e-04 eta_s=48.5": one line for logs,
/// followed by " phase=settling phase_fraction=0.350 phase_eta_s=12.3 phase_time_s=0.1 estimate=steps"
/// when the record has a phase.
std::string renderProgressLine(const proto::JobStatus& job);

/// Draws a job's progress on a stream (stderr): a bar when `tty`, plain lines otherwise (only when the
/// state, the phase or a percentage changed, so a log is not flooded).
class ProgressBar {
 public:
  ProgressBar(std::FILE* out, bool tty) : out_(out), tty_(tty) {}
  ~ProgressBar() { finish(); }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Shows the job as it is now.
  void update(const proto::JobStatus& job);
  /// Ends the bar's line (a newline after the last redraw); idempotent.
  void finish();

 private:
  std::FILE* out_;
  bool tty_;
  bool drawn_ = false;
  std::string last_;  ///< the last plain line's state and percentage, to skip repeats
};

}  // namespace runout::client
