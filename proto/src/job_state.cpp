#include "proto/job_state.h"

#include <array>

namespace runout::proto {
namespace {
constexpr std::array<std::string_view, kJobStateCount> kJobStateNames = {"PENDING", "RUNNING", "COMPLETED",
                                                                         "FAILED", "CANCELLED"};
}  // namespace

std::string_view jobStateName(JobState state) { return kJobStateNames.at(static_cast<std::size_t>(state)); }

std::optional<JobState> jobStateFromName(std::string_view name) {
  for (std::size_t i = 0; i < kJobStateNames.size(); ++i) {
    if (kJobStateNames[i] == name) return static_cast<JobState>(i);
  }
  return std::nullopt;
}

bool isTerminal(JobState state) {
  return state == JobState::kCompleted || state == JobState::kFailed || state == JobState::kCancelled;
}

bool isValidTransition(JobState from, JobState to) {
  switch (from) {
    case JobState::kPending:
      return to == JobState::kRunning || to == JobState::kCancelled;
    case JobState::kRunning:
      return to == JobState::kCompleted || to == JobState::kFailed || to == JobState::kCancelled ||
             to == JobState::kPending;
    case JobState::kCompleted:
    case JobState::kFailed:
    case JobState::kCancelled:
      return false;
  }
  return false;
}

}  // namespace runout::proto
