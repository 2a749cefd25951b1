// What a Slurm job state means for a runout attempt (docs/server.md "Slurm states"): the mapping the
// Slurm backend applies to `squeue` and `scontrol show job` output, pure so it is tested without Slurm.
// States as Slurm 22.05 names them (squeue %T, scontrol JobState); observed ones in
// docs/slurm-test-cluster.md. A job absent from squeue is never taken as completed: its end state comes
// from scontrol (or sacct), and a job neither knows is lost (requeued), not done.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace runout::runoutd {

/// The attempt's fate for one Slurm job state.
enum class SlurmFate {
  kQueued,     ///< PENDING, CONFIGURING, REQUEUED, REQUEUE_HOLD, REQUEUE_FED, RESV_DEL_HOLD, SUSPENDED...:
               ///< not running yet (the job shows PENDING to its user); keep waiting
  kRunning,    ///< RUNNING, COMPLETING, STAGE_OUT, SIGNALING, RESIZING: the worker runs (or is ending)
  kCompleted,  ///< COMPLETED (exit 0): the worker's final report decides (its done message, or
               ///< summary.json in the job folder); without either the job FAILS
  kFailed,     ///< FAILED, TIMEOUT, OUT_OF_MEMORY, DEADLINE, CANCELLED (by someone else than runoutd):
               ///< the job FAILS with Slurm's state and reason (CANCELLED after our cancel: CANCELLED)
  kLost,       ///< NODE_FAIL, PREEMPTED, BOOT_FAIL, LAUNCH_FAILED, REVOKED, SPECIAL_EXIT: not the job's
               ///< fault; requeued within --max-attempts
};

/// The fate of a state name (upper case as Slurm prints it; a trailing "+" or " by UID" is ignored).
/// nullopt for a name this build does not know (the backend then keeps polling and logs it once).
std::optional<SlurmFate> slurmFate(std::string_view state);

/// One job as `scontrol show job -o ID` prints it: its JobState, Reason and ExitCode fields.
struct SlurmJobInfo {
  std::string state;      ///< "COMPLETED"
  std::string reason;     ///< "None", "NonZeroExitCode", "TimeLimit", "NodeDown"
  std::string exit_code;  ///< "0:0" (code:signal)
};

/// Parses the one-line `scontrol show job -o` output ("JobId=17 JobName=... JobState=FAILED Reason=...
/// ... ExitCode=3:0 ..."); nullopt without a JobState field.
std::optional<SlurmJobInfo> parseScontrolJob(std::string_view line);

/// A job id as squeue's %i prints it: a plain job ("124"), one array task ("123_4"), or the array tasks
/// still pending in one record ("123_[0-19]", "123_[5,7,9-12%4]": Slurm folds them until they start).
struct SqueueId {
  std::string job;                           ///< "124", or the array's id "123"
  std::vector<std::pair<long, long>> tasks;  ///< inclusive task ranges; empty: not an array task
  /// True when this record stands for array task `task` of array `array`.
  bool holds(std::string_view array, long task) const;
};

/// Parses one %i field; nullopt for anything else (a header, a truncated field: the backend then asks
/// scontrol about its jobs instead of guessing).
std::optional<SqueueId> parseSqueueId(std::string_view field);

/// The sbatch --time of a job [whole minutes]: factor x estimate_s, at least min_minutes, at most
/// max_minutes (0: no cap), rounded up.
long slurmTimeLimitMinutes(double estimate_s, double factor, double min_minutes, double max_minutes);

}  // namespace runout::runoutd
