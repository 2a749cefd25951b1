// Worker processes: fork+exec of runout-worker, and the readable reason of a process's end.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

#include "shared/base/status.h"

namespace runout::runoutd {

/// Starts `exe` with `args` (argv[1..]) in a new process: stdout and stderr go to `log_path` (appended),
/// every other inherited descriptor is closed, and the child gets SIGKILL when runoutd dies
/// (PR_SET_PDEATHSIG), so a crashed server leaves no worker writing into a job folder that the
/// restarted server will rerun. `extra_env` ("NAME=value") is added to the inherited environment: the
/// way to hand a child a secret (argv is visible to every local user in `ps`).
/// `address_space_bytes` > 0 sets the child's RLIMIT_AS (soft and hard) before exec: an allocation past
/// it fails in the worker (std::bad_alloc), which reports it as the job's error. Returns the pid.
Result<pid_t> spawnProcess(const std::string& exe, const std::vector<std::string>& args,
                           const std::string& log_path, const std::vector<std::string>& extra_env = {},
                           std::uint64_t address_space_bytes = 0);

/// A waitpid status as a job's error: "worker exited with code 3", "worker killed by signal 9 (SIGKILL)".
std::string describeExit(int wait_status);

/// The folder of the running executable (/proc/self/exe), for finding runout-worker beside runoutd.
std::string selfDir();

}  // namespace runout::runoutd
