// Printing of errors, job records and summaries; see client/printing.h.
#include "client/printing.h"

#include <cmath>
#include <cstdio>
#include <iostream>

namespace runout::client {

namespace {

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

/// "2026-12-13 16:43:55" from a timestamp (UTC, seconds).
std::string shortTime(proto::UnixMillis t_ms) {
  std::string s = proto::formatTimestamp(t_ms);  // 2026-12-13T16:43:55.123Z
  if (s.size() >= 19) {
    s = s.substr(0, 19);
    s[10] = ' ';
  }
  return s;
}

std::string orDash(const std::optional<proto::UnixMillis>& t) { return t ? shortTime(*t) : "-"; }

}  // namespace

Failure transportFailure(const Error& error) {
  if (error.code == ErrorCode::kUnavailable) return Failure{ExitCode::kUnreachable, "unreachable", error};
  return Failure{ExitCode::kInternal, std::string(errorCodeName(error.code)), error};
}

Failure serverFailure(const Error& error) {
  return Failure{exitCodeFor(error.code, error.path), std::string(errorCodeName(error.code)), error};
}

Failure localFailure(ExitCode exit, std::string code, Error error) {
  return Failure{exit, std::move(code), std::move(error)};
}

nlohmann::json failureJson(const Failure& failure) {
  return nlohmann::json{
      {"ok", false},
      {"error", {{"code", failure.code}, {"message", failure.error.message}, {"path", failure.error.path}}}};
}

void printJsonLine(const nlohmann::json& value) {
  // Replace invalid UTF-8 rather than throw: a message may quote bytes from a file.
  std::cout << value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n" << std::flush;
}

int report(const GlobalOptions& options, const Failure& failure) {
  if (options.json) printJsonLine(failureJson(failure));
  std::cerr << "runout" << (options.command.empty() ? "" : " " + options.command) << ": [" << failure.code
            << "] " << failure.error.describe() << "\n";
  return toInt(failure.exit);
}

std::string jobTableHeader() {
  return format("%-14s %-10s %7s %10s  %-19s  %s", "JOB", "STATE", "DONE", "SIM_TIME", "CREATED", "SWEEP");
}

std::string formatJobRow(const proto::JobStatus& job) {
  return format("%-14s %-10s %6.1f%% %9.4gs  %-19s  %s", job.job_id.c_str(),
                std::string(proto::jobStateName(job.state)).c_str(), 100.0 * job.progress.fraction,
                job.progress.time_s, shortTime(job.created_at_ms).c_str(),
                job.sweep_id ? job.sweep_id->c_str() : "-");
}

std::string formatJobDetail(const proto::JobStatus& job) {
  std::string out;
  auto line = [&](const char* key, const std::string& value) {
    out += format("%-12s %s\n", key, value.c_str());
  };
  line("job", job.job_id);
  line("user", job.user);
  line("state", std::string(proto::jobStateName(job.state)));
  line("progress", format("%.1f %% (t = %.4g s, KE = %.3e J, eta %s)", 100.0 * job.progress.fraction,
                          job.progress.time_s, job.progress.kinetic_energy_J,
                          job.progress.eta_s ? formatDuration(*job.progress.eta_s).c_str() : "unknown"));
  if (job.sweep_id) line("sweep", *job.sweep_id + " " + job.sweep_point.dump());
  line("created", shortTime(job.created_at_ms));
  line("started", orDash(job.started_at_ms));
  line("finished", orDash(job.finished_at_ms));
  line("attempts", std::to_string(job.attempts));
  line("seq", std::to_string(job.seq));
  if (job.error) line("error", *job.error);
  return out;
}

std::string formatSummary(const nlohmann::json& s) {
  std::string out;
  auto num = [&](const char* key) -> std::optional<double> {
    if (!s.is_object() || !s.contains(key) || !s[key].is_number()) return std::nullopt;
    return s[key].get<double>();
  };
  auto str = [&](const char* key) -> std::string {
    if (!s.is_object() || !s.contains(key) || !s[key].is_string()) return "";
    return s[key].get<std::string>();
  };
  if (const std::string st = str("status"); !st.empty()) out += format("%-12s %s\n", "status", st.c_str());
  if (const std::string m = str("message"); !m.empty()) out += format("%-12s %s\n", "message", m.c_str());
  if (auto n = num("n_grains")) out += format("%-12s %.0f (%s)\n", "grains", *n, str("grain_model").c_str());
  if (auto r = num("runout")) {
    out += format("%-12s R = (R_inf - R_i)/R_i = %.4f", "run-out", *r);
    if (auto ri = num("R_inf_m")) out += format(", R_inf = %.4g m", *ri);
    if (auto r0 = num("R_i_m")) out += format(" (R_i = %.4g m)", *r0);
    out += "\n";
  }
  if (auto a = num("alpha")) {
    out += format("%-12s alpha = %.4g", "aspect", *a);
    if (auto ae = num("alpha_eff")) out += format(", alpha_eff = %.4g", *ae);
    out += "\n";
  }
  if (auto h = num("halt_time_s")) out += format("%-12s %.4f s after release\n", "halt time", *h);
  return out;
}

std::string formatDuration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "-";
  if (seconds < 60) return format("%.1f s", seconds);
  const long long s = std::llround(seconds);
  if (s < 3600) return format("%lld min %02lld s", s / 60, s % 60);
  return format("%lld h %02lld min", s / 3600, (s % 3600) / 60);
}

}  // namespace runout::client
