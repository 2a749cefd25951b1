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

std::string renderProgressBar(const proto::JobStatus& job, int bar_width) {
  const double f = clamped(job.progress.fraction);
  const int width = std::max(1, bar_width);
  const int filled = static_cast<int>(std::floor(f * width + 1e-9));
  std::string out = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                    std::string(static_cast<std::size_t>(width - filled), '.') + "] ";
  out += fmt("%5.1f %%  ", 100.0 * f);
  out += std::string(proto::jobStateName(job.state));
  out += fmt("  t = %.4g s", job.progress.time_s);
  out += fmt("  KE = %.2e J", job.progress.kinetic_energy_J);
  if (job.progress.eta_s) out += "  eta " + formatDuration(*job.progress.eta_s);
  return out;
}

std::string renderProgressLine(const proto::JobStatus& job) {
  std::string out = job.job_id + " " + std::string(proto::jobStateName(job.state));
  out += fmt(" fraction=%.3f", clamped(job.progress.fraction));
  out += fmt(" time_s=%.4g", job.progress.time_s);
  out += fmt(" kinetic_energy_J=%.3e", job.progress.kinetic_energy_J);
  if (job.progress.eta_s) out += fmt(" eta_s=%.1f", *job.progress.eta_s);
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
  const std::string key =
      std::string(proto::jobStateName(job.state)) + fmt(" %.0f", 100.0 * clamped(job.progress.fraction));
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
