// The local backend (backend.h): each attempt is a runout-worker child process of runoutd on this host,
// as runoutd has always run them. Internal to runoutd.
#pragma once

#include <sys/types.h>

#include <map>
#include <string>

#include "backend.h"

namespace runout::runoutd {

/// Worker processes here: fork+exec (process.h), SIGKILL, waitpid.
class LocalBackend final : public Backend {
 public:
  /// `jobs`: attempts at once (--jobs).
  explicit LocalBackend(int jobs) : jobs_(jobs) {}
  std::string_view name() const override { return "local"; }
  int slots() const override { return jobs_; }
  /// Starts the worker with the secret in its environment and its RLIMIT_AS; "pid N".
  Result<std::string> launch(const LaunchSpec& spec) override;
  /// Nothing: the cancel went over the channel, and the grace deadline kills a worker that ignores it.
  void cancel(const std::string& identity, bool connected) override;
  /// SIGKILL.
  void kill(const std::string& identity) override;
  /// waitpid(WNOHANG) for every child that ended.
  std::vector<AttemptEnd> poll() override;
  /// SIGKILL every worker and wait for each.
  void shutdown() override;

 private:
  int jobs_;
  std::map<pid_t, std::string> identity_by_pid_;
  std::map<std::string, pid_t> pid_by_identity_;
};

}  // namespace runout::runoutd
