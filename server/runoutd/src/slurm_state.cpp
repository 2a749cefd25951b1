#include "server/runoutd/slurm_state.h"

#include <algorithm>
#include <cmath>

namespace runout::runoutd {

std::optional<SlurmFate> slurmFate(std::string_view state) {
  // "CANCELLED by 0" (scontrol) and "COMPLETING+" style suffixes name the same state.
  if (const auto space = state.find(' '); space != std::string_view::npos) state = state.substr(0, space);
  while (!state.empty() && state.back() == '+') state.remove_suffix(1);
  using F = SlurmFate;
  struct Row {
    std::string_view name;
    F fate;
  };
  static constexpr Row kRows[] = {
      {"PENDING", F::kQueued},      {"CONFIGURING", F::kQueued},   {"REQUEUED", F::kQueued},
      {"REQUEUE_HOLD", F::kQueued}, {"REQUEUE_FED", F::kQueued},   {"RESV_DEL_HOLD", F::kQueued},
      {"SUSPENDED", F::kQueued},    {"STOPPED", F::kQueued},       {"RUNNING", F::kRunning},
      {"COMPLETING", F::kRunning},  {"STAGE_OUT", F::kRunning},    {"SIGNALING", F::kRunning},
      {"RESIZING", F::kRunning},    {"COMPLETED", F::kCompleted},  {"FAILED", F::kFailed},
      {"TIMEOUT", F::kFailed},      {"OUT_OF_MEMORY", F::kFailed}, {"DEADLINE", F::kFailed},
      {"CANCELLED", F::kFailed},    {"NODE_FAIL", F::kLost},       {"PREEMPTED", F::kLost},
      {"BOOT_FAIL", F::kLost},      {"LAUNCH_FAILED", F::kLost},   {"REVOKED", F::kLost},
      {"SPECIAL_EXIT", F::kLost},
  };
  for (const Row& r : kRows) {
    if (r.name == state) return r.fate;
  }
  return std::nullopt;
}

std::optional<SlurmJobInfo> parseScontrolJob(std::string_view line) {
  // Fields are "Key=Value" separated by spaces; values of the three we read have no spaces.
  auto field = [&](std::string_view key) -> std::optional<std::string> {
    std::size_t at = 0;
    while ((at = line.find(key, at)) != std::string_view::npos) {
      const bool starts = at == 0 || line[at - 1] == ' ' || line[at - 1] == '\n';
      if (starts && at + key.size() < line.size() && line[at + key.size()] == '=') {
        const std::size_t from = at + key.size() + 1;
        const std::size_t to = line.find_first_of(" \n", from);
        return std::string(line.substr(from, to == std::string_view::npos ? line.npos : to - from));
      }
      at += key.size();
    }
    return std::nullopt;
  };
  auto state = field("JobState");
  if (!state || state->empty()) return std::nullopt;
  SlurmJobInfo info;
  info.state = *state;
  info.reason = field("Reason").value_or("");
  info.exit_code = field("ExitCode").value_or("");
  return info;
}

namespace {
// A non-negative decimal number filling all of `s`, at most 18 digits (no overflow).
std::optional<long> number(std::string_view s) {
  if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string_view::npos) {
    return std::nullopt;
  }
  long v = 0;
  for (char c : s) v = v * 10 + (c - '0');
  return v;
}
}  // namespace

bool SqueueId::holds(std::string_view array, long task) const {
  if (job != array) return false;
  for (const auto& [lo, hi] : tasks) {
    if (task >= lo && task <= hi) return true;
  }
  return false;
}

std::optional<SqueueId> parseSqueueId(std::string_view field) {
  while (!field.empty() && (field.back() == ' ' || field.back() == '\n' || field.back() == '\r')) {
    field.remove_suffix(1);
  }
  while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
  SqueueId id;
  const auto us = field.find('_');
  if (us == std::string_view::npos) {
    if (!number(field)) return std::nullopt;
    id.job = std::string(field);
    return id;
  }
  const std::string_view job = field.substr(0, us);
  std::string_view rest = field.substr(us + 1);
  if (!number(job)) return std::nullopt;
  id.job = std::string(job);
  if (const auto t = number(rest)) {  // one task: "123_4"
    id.tasks.emplace_back(*t, *t);
    return id;
  }
  // "[a-b,c,d-e%K]": a pending range; the throttle after % says how many may run, not which.
  if (rest.size() < 3 || rest.front() != '[' || rest.back() != ']') return std::nullopt;
  rest = rest.substr(1, rest.size() - 2);
  if (const auto pct = rest.find('%'); pct != std::string_view::npos) {
    if (!number(rest.substr(pct + 1))) return std::nullopt;
    rest = rest.substr(0, pct);
  }
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string_view part = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    const auto dash = part.find('-');
    const auto lo = number(part.substr(0, dash));
    const auto hi = dash == std::string_view::npos ? lo : number(part.substr(dash + 1));
    if (!lo || !hi || *hi < *lo) return std::nullopt;
    id.tasks.emplace_back(*lo, *hi);
    if (comma != std::string_view::npos && rest.empty()) return std::nullopt;  // "1,"
  }
  if (id.tasks.empty()) return std::nullopt;
  return id;
}

long slurmTimeLimitMinutes(double estimate_s, double factor, double min_minutes, double max_minutes) {
  double minutes = std::max(0.0, estimate_s) * factor / 60.0;
  minutes = std::max(minutes, min_minutes);
  if (max_minutes > 0) minutes = std::min(minutes, max_minutes);
  return std::max(1L, static_cast<long>(std::ceil(minutes)));
}

}  // namespace runout::runoutd
