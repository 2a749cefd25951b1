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

long slurmTimeLimitMinutes(double estimate_s, double factor, double min_minutes, double max_minutes) {
  double minutes = std::max(0.0, estimate_s) * factor / 60.0;
  minutes = std::max(minutes, min_minutes);
  if (max_minutes > 0) minutes = std::min(minutes, max_minutes);
  return std::max(1L, static_cast<long>(std::ceil(minutes)));
}

}  // namespace runout::runoutd
