#include "local_backend.h"

#include <signal.h>
#include <sys/wait.h>

#include <cerrno>
#include <sstream>

#include "server/runoutd/process.h"
#include "server/runoutd/worker_auth.h"

namespace runout::runoutd {

Result<std::string> LocalBackend::launch(const LaunchSpec& spec) {
  std::ostringstream interval;
  interval << spec.progress_interval_s;
  auto pid = spawnProcess(
      spec.worker_exe,
      {"--endpoint", spec.worker_endpoint, "--job-id", spec.job_id, "--attempt", std::to_string(spec.attempt),
       "--config", spec.config_path, "--out-dir", spec.out_dir, "--progress-interval-s", interval.str(),
       "--max-threads", std::to_string(spec.threads)},
      spec.out_dir + "/worker.log", {std::string(kWorkerSecretEnv) + "=" + spec.secret}, spec.memory_limit);
  if (!pid) return Error{pid.error().code, "cannot start worker: " + pid.error().message, ""};
  identity_by_pid_[*pid] = spec.identity;
  pid_by_identity_[spec.identity] = *pid;
  return "pid " + std::to_string(*pid);
}

void LocalBackend::cancel(const std::string&, bool) {}

void LocalBackend::kill(const std::string& identity) {
  const auto it = pid_by_identity_.find(identity);
  if (it != pid_by_identity_.end()) ::kill(it->second, SIGKILL);
}

std::vector<AttemptEnd> LocalBackend::poll() {
  std::vector<AttemptEnd> ended;
  for (;;) {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) break;
    const auto it = identity_by_pid_.find(pid);
    if (it == identity_by_pid_.end()) continue;
    AttemptEnd end;
    end.identity = it->second;
    end.how = AttemptEnd::How::kExited;
    end.exit_ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    end.reason = describeExit(status);
    end.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    pid_by_identity_.erase(it->second);
    identity_by_pid_.erase(it);
    ended.push_back(std::move(end));
  }
  return ended;
}

void LocalBackend::shutdown() {
  for (const auto& [pid, identity] : identity_by_pid_) ::kill(pid, SIGKILL);
  for (const auto& [pid, identity] : identity_by_pid_) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  identity_by_pid_.clear();
  pid_by_identity_.clear();
}

}  // namespace runout::runoutd
