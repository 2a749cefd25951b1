// Running a short command and reading what it prints (the Slurm backend's sbatch, squeue, scontrol,
// scancel, sacct). Internal to runoutd.
#pragma once

#include <string>
#include <vector>

#include "shared/base/status.h"

namespace runout::runoutd {

/// What a command did.
struct CommandOutput {
  int exit_code = -1;  ///< its exit code; -1 when a signal ended it
  std::string out;     ///< its stdout (at most 4 MiB kept)
  std::string err;     ///< its stderr (at most 64 KiB kept)
};

/// Runs argv[0] (looked up in PATH) with argv[1..], stdin /dev/null, signal mask and dispositions reset,
/// waits at most `timeout_s` (then SIGKILL, an error). kIo when it cannot start. Blocks the caller: the
/// Slurm commands answer in milliseconds; the timeout bounds a hung slurmctld.
Result<CommandOutput> runCommand(const std::vector<std::string>& argv, double timeout_s);

}  // namespace runout::runoutd
