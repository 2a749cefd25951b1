// The life of a job: the one state enum of the project and its one transition table. The wire (proto),
// the job store (server/store: its CHECK constraint lists the same names) and the scheduler all use this
// enum; nothing converts between two enums through their names any more. PROTOCOL.md section 8 draws it.
#pragma once

#include <optional>
#include <string_view>

namespace runout::proto {

/// The life of a job (PROTOCOL.md, "Job states"). JSON and the store: the upper-case name. Terminal:
/// kCompleted, kFailed, kCancelled.
enum class JobState {
  kPending,    ///< "PENDING": accepted and stored, waiting for a worker
  kRunning,    ///< "RUNNING": an attempt was claimed for a worker (local process or a backend's job)
  kCompleted,  ///< "COMPLETED": finished; its result and files are available (terminal)
  kFailed,     ///< "FAILED": stopped with an error, see the status's error (terminal)
  kCancelled,  ///< "CANCELLED": stopped on request (terminal)
};

/// Number of JobState values.
inline constexpr int kJobStateCount = 5;

/// "PENDING", "RUNNING", ...
std::string_view jobStateName(JobState state);
/// The state of a name (exact, upper case), or nullopt.
std::optional<JobState> jobStateFromName(std::string_view name);
/// COMPLETED, FAILED and CANCELLED: no transition leaves them.
bool isTerminal(JobState state);
/// The one transition table: PENDING -> RUNNING (claim) | CANCELLED; RUNNING -> COMPLETED | FAILED |
/// CANCELLED | PENDING (requeued after a lost worker or backend job). Nothing leaves a terminal state.
/// There is no PENDING -> FAILED: a job fails in an attempt (its worker reports why, or the backend
/// does), never without one; a config that cannot run is refused at submit.
bool isValidTransition(JobState from, JobState to);

}  // namespace runout::proto
