// The worker channel's authentication (docs/server.md "The worker channel"): a random per-attempt secret
// that runoutd hands to the runout-worker it starts, in the environment (never argv: `ps` shows argv to
// every local user, while /proc/PID/environ is readable only by the same user and root). The worker
// sends it as "token" in every message; the server drops, and logs, any message for a job whose token
// is not that attempt's, or that comes from another connection than the one that proved the token
// first. Shared by runoutd and runout-worker; a remote or Slurm worker can be handed the same secret.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "shared/base/status.h"

namespace runout::runoutd {

/// The environment variable that carries the secret to the worker.
inline constexpr const char* kWorkerSecretEnv = "RUNOUT_WORKER_SECRET";

/// 32 bytes from /dev/urandom as 64 lower-case hex digits (kIo when the device cannot be read).
Result<std::string> newWorkerSecret();

/// Compares two secrets in time independent of where they differ (no early exit), so a peer cannot
/// find the secret byte by byte from reply timing.
bool secretsEqual(std::string_view a, std::string_view b);

/// The worker's side: reads kWorkerSecretEnv, then overwrites the value in this process's environment
/// block and unsets it (so neither /proc/self/environ nor a child process shows it any more). nullopt
/// when it is not set.
std::optional<std::string> takeWorkerSecretFromEnv();

}  // namespace runout::runoutd
