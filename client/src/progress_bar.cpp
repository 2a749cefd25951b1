// The progress line of `runout watch`; see client/progress_bar.h.
#include "client/progress_bar.h"

#include <algorithm>
#include <cmath>

#include "client/printing.h"

namespace runout::client {

namespace {

std::string fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

double clamped(double fraction) { return std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0; }

}  // namespace

std::string renderPhase(const proto::Progress& p) {
  if (!p.phase) return "";
  std::string out = *p.phase;
  if (p.phase_fraction) out += fmt(" %.1f %%", 100.0 * clamped(*p.phase_fraction));
  if (p.phase_eta_s) out += " eta " + formatDuration(*p.phase_eta_s);
  if (p.phase_estimate && *p.phase_estimate != "none") out += " (" + *p.phase_estimate + ")";
  return out;
}

std::string renderProgressBar(const proto::JobStatus& job, int bar_width) {
  const proto::Progress& p = job.progress;
  // With a phase, the bar is the phase's own fraction (a building phase without one shows empty): the
  // whole run's fraction is an estimate of estimates, the phase's is what is measured now.
  const bool phased = p.phase.has_value();
  const double f = phased ? clamped(p.phase_fraction.value_or(0.0)) : clamped(p.fraction);
  const int width = std::max(1, bar_width);
  const int filled = static_cast<int>(std::floor(f * width + 1e-9));
  std::string out = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                    std::string(static_cast<std::size_t>(width - filled), '.') + "] ";
  if (phased) {
    out += std::string(proto::jobStateName(job.state)) + "  " + renderPhase(p);
    out += fmt("  | run %.1f %%", 100.0 * clamped(p.fraction));
  } else {
    out += fmt("%5.1f %%  ", 100.0 * f);
    out += std::string(proto::jobStateName(job.state));
  }
  out += fmt("  t = %.4g s", p.time_s);
  out += fmt("  KE = %.2e J", p.kinetic_energy_J);
  if (p.eta_s) out += "  eta " + formatDuration(*p.eta_s);
  return out;
}

std::string renderProgressLine(const proto::JobStatus& job) {
  const proto::Progress& p = job.progress;
  std::string out = job.job_id + " " + std::string(proto::jobStateName(job.state));
  out += fmt(" fraction=%.3f", clamped(p.fraction));
  out += fmt(" time_s=%.4g", p.time_s);
  out += fmt(" kinetic_energy_J=%.3e", p.kinetic_energy_J);
  if (p.eta_s) out += fmt(" eta_s=%.1f", *p.eta_s);
  if (p.phase) {
    out += " phase=" + *p.phase;
    if (p.phase_fraction) out += fmt(" phase_fraction=%.3f", clamped(*p.phase_fraction));
    if (p.phase_eta_s) out += fmt(" phase_eta_s=%.1f", *p.phase_eta_s);
    if (p.phase_time_s) out += fmt(" phase_time_s=%.4g", *p.phase_time_s);
    if (p.phase_estimate) out += " estimate=" + *p.phase_estimate;
  }
  if (job.error) out += " error=" + *job.error;
  return out;
}

void ProgressBar::update(const proto::JobStatus& job) {
  if (tty_) {
    // \r and erase-line (ESC [ 2 K) redraw in place; 30 cells leave room for the numbers on 80 columns.
    std::fprintf(out_, "\r\x1b[2K%s %s", job.job_id.c_str(), renderProgressBar(job, 30).c_str());
    std::fflush(out_);
    drawn_ = true;
    return;
  }
  // A new line when the state, the phase or a percentage (the run's or the phase's) changed.
  const proto::Progress& p = job.progress;
  const std::string key = std::string(proto::jobStateName(job.state)) +
                          fmt(" %.0f", 100.0 * clamped(p.fraction)) + " " + p.phase.value_or("") +
                          fmt(" %.0f", 100.0 * clamped(p.phase_fraction.value_or(0.0)));
  if (key == last_) return;
  last_ = key;
  std::fprintf(out_, "%s\n", renderProgressLine(job).c_str());
  std::fflush(out_);
}

void ProgressBar::finish() {
  if (tty_ && drawn_) {
    std::fprintf(out_, "\n");
    std::fflush(out_);
  }
  drawn_ = false;
}

}  // namespace runout::client
