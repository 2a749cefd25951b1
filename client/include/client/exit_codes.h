// Exit codes of the runout CLI (documented in README.md). Stable: scripts test them.
#pragma once

namespace runout::client {

enum class ExitCode {
  kOk = 0,             ///< success
  kInternal = 1,       ///< unexpected error (a bug)
  kUsage = 2,          ///< bad command line or unreadable input file
  kUnreachable = 3,    ///< server unreachable (service commands)
  kJobFailed = 4,      ///< the job ran and failed (numerical failure, worker crash)
  kInvalidConfig = 5,  ///< the config was rejected: the message names the JSON path and allowed range
  kCancelled = 6,      ///< the job was cancelled
  kIo = 7,             ///< an output could not be written
};

}  // namespace runout::client
