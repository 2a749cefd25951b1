// Exit codes of the runout CLI (documented in docs/cli.md and README.md). Stable: scripts test them.
#pragma once

#include <string_view>

#include "shared/base/status.h"

namespace runout::client {

enum class ExitCode {
  kOk = 0,           ///< success
  kInternal = 1,     ///< unexpected error (a bug, or a server reply the client cannot read)
  kUsage = 2,        ///< bad command line or unreadable input file (CLI11's parse errors map here)
  kUnreachable = 3,  ///< server unreachable: no reply after the Lazy Pirate retries (retry later)
  kJobFailed = 4,    ///< the job ran and failed (numerical failure, worker crash)
  kInvalidConfig =
      5,              ///< the config was rejected (locally or by the server): the message names the JSON path
  kCancelled = 6,     ///< the job was cancelled
  kIo = 7,            ///< a file could not be read or written
  kNotFound = 8,      ///< no such job, sweep or file, or it belongs to another user (forbidden)
  kWatchTimeout = 9,  ///< `watch --timeout-s` ran out before the job reached a terminal state
  kConflict =
      10,  ///< not possible in the job's state (result of an unfinished job), a reused key, or a quota
};

/// The process exit status of a code.
constexpr int toInt(ExitCode code) { return static_cast<int>(code); }

/// The exit code for an error reply of the server (or a local check): not_found and forbidden give 8;
/// the input codes (wrong_type, missing_field, unknown_field, out_of_range, invalid_argument,
/// limit_exceeded) give 5 when `path` is inside a config (/config, /base, /grid) and 2 otherwise (a bad
/// id or option); conflict 10; unavailable 3; io 7; numerical 4; cancelled 6; anything else 1.
ExitCode exitCodeFor(ErrorCode code, std::string_view path);

}  // namespace runout::client
