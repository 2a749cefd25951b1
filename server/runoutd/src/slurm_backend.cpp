#include "slurm_backend.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "command.h"
#include "pipeline/column_job.h"
#include "server/runoutd/slurm_state.h"

namespace runout::runoutd {

namespace {

constexpr double kCommandTimeoutS = 30;

// A word for /bin/sh in single quotes.
std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

}  // namespace

Result<std::string> SlurmBackend::launch(const LaunchSpec& spec) {
  // The secret in a file only the service user reads: Slurm keeps a job's environment and script in its
  // state and shows the environment to `scontrol show job --details`, so neither may carry it.
  const std::string secret_path = spec.out_dir + "/worker.secret";
  {
    const int fd = ::open(secret_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0600);
    if (fd < 0) return Error{ErrorCode::kIo, "cannot write " + secret_path, ""};
    const std::string line = spec.secret + "\n";
    const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
    ::close(fd);
    if (!ok) return Error{ErrorCode::kIo, "cannot write " + secret_path, ""};
  }
  std::ostringstream interval;
  interval << spec.progress_interval_s;
  std::ostringstream script;
  script << "#!/bin/sh\n# runoutd: job " << spec.job_id << ", attempt " << spec.attempt << "\nexec "
         << shellQuote(spec.worker_exe) << " --endpoint " << shellQuote(spec.worker_endpoint) << " --job-id "
         << shellQuote(spec.job_id) << " --attempt " << spec.attempt << " --config "
         << shellQuote(spec.config_path) << " --out-dir " << shellQuote(spec.out_dir)
         << " --progress-interval-s " << interval.str() << " --max-threads " << spec.threads
         << " --secret-file " << shellQuote(secret_path) << " >> " << shellQuote(spec.out_dir + "/worker.log")
         << " 2>&1\n";
  const std::string script_path = spec.out_dir + "/slurm-job.sh";
  if (auto w = pipeline::writeFileAtomic(script_path, script.str()); !w) return w.error();
  ::chmod(script_path.c_str(), 0700);
  const long minutes = slurmTimeLimitMinutes(spec.time_limit_s, options_.time_limit_factor,
                                             options_.min_time_limit_min, spec.max_time_limit_s / 60.0);
  std::vector<std::string> argv = {
      options_.sbatch, "--parsable", "--job-name=runout-" + spec.job_id + "-" + std::to_string(spec.attempt),
      "--ntasks=1", "--cpus-per-task=" + std::to_string(spec.threads), "--time=" + std::to_string(minutes),
      // Slurm must not rerun it behind our back: a lost attempt is requeued by
      // runoutd as a new attempt with a new token, counted against
      // --max-attempts.
      "--no-requeue", "--chdir=" + spec.out_dir, "--output=" + spec.out_dir + "/slurm-%j.out"};
  if (!options_.partition.empty()) argv.push_back("--partition=" + options_.partition);
  if (!options_.account.empty()) argv.push_back("--account=" + options_.account);
  if (!options_.qos.empty()) argv.push_back("--qos=" + options_.qos);
  argv.insert(argv.end(), options_.extra_args.begin(), options_.extra_args.end());
  argv.push_back(script_path);
  auto out = runCommand(argv, kCommandTimeoutS);
  if (!out) return Error{out.error().code, "sbatch: " + out.error().message, ""};
  if (out->exit_code != 0) {
    return Error{ErrorCode::kUnavailable,
                 "sbatch refused the job (exit " + std::to_string(out->exit_code) + "): " + trim(out->err),
                 ""};
  }
  // --parsable: "ID" or "ID;CLUSTER".
  std::string id = trim(out->out);
  if (const auto semi = id.find(';'); semi != std::string::npos) id = id.substr(0, semi);
  if (id.empty() || id.find_first_not_of("0123456789_") != std::string::npos) {
    return Error{ErrorCode::kInternal, "sbatch printed no job id: " + trim(out->out), ""};
  }
  jobs_[id] = Job{spec.identity, false};
  id_by_identity_[spec.identity] = id;
  return "slurm " + id;
}

void SlurmBackend::scancel(const std::string& slurm_id) {
  auto out = runCommand({options_.scancel, slurm_id}, kCommandTimeoutS);
  // A job that ended a moment ago is no failure to report.
  if (out && out->exit_code != 0 && out->err.find("already completing or completed") != std::string::npos)
    return;
  if (!out || out->exit_code != 0) {
    std::cerr << "runoutd: scancel " << slurm_id
              << " failed: " << (out ? trim(out->err) : out.error().message) << std::endl;
  }
}

void SlurmBackend::cancel(const std::string& identity, bool connected) {
  const auto it = id_by_identity_.find(identity);
  if (it == id_by_identity_.end()) return;
  jobs_[it->second].cancelled_by_us = true;
  if (!connected) scancel(it->second);
}

void SlurmBackend::kill(const std::string& identity) {
  const auto it = id_by_identity_.find(identity);
  if (it == id_by_identity_.end()) return;
  jobs_[it->second].cancelled_by_us = true;
  scancel(it->second);
}

std::optional<AttemptEnd> SlurmBackend::endOf(const std::string& id, const Job& job,
                                              const std::string& squeue_state) {
  AttemptEnd end;
  end.identity = job.identity;
  std::optional<SlurmJobInfo> info;
  auto shown = runCommand({options_.scontrol, "show", "job", "-o", id}, kCommandTimeoutS);
  if (shown && shown->exit_code == 0) info = parseScontrolJob(shown->out);
  if (!info && options_.use_sacct) {
    auto acct = runCommand({options_.sacct, "-n", "-X", "-P", "-j", id, "-o", "State,Reason,ExitCode"},
                           kCommandTimeoutS);
    if (acct && acct->exit_code == 0) {
      std::istringstream lines(acct->out);
      std::string line;
      if (std::getline(lines, line) && !line.empty()) {
        SlurmJobInfo i;
        std::istringstream fields(line);
        std::getline(fields, i.state, '|');
        std::getline(fields, i.reason, '|');
        std::getline(fields, i.exit_code, '|');
        info = i;
      }
    }
  }
  if (!info) {
    if (!shown) return std::nullopt;  // scontrol did not answer: ask again at the next poll
    // Neither squeue nor scontrol (nor sacct) knows it: never "completed". Requeued as a new attempt.
    end.how = AttemptEnd::How::kLost;
    end.reason = "Slurm job " + id + " vanished (squeue and scontrol no longer know it; its end is unknown)";
    return end;
  }
  const auto fate = slurmFate(info->state);
  if (!fate) {
    if (unknown_states_logged_.insert(info->state).second) {
      std::cerr << "runoutd: Slurm job " << id << " is in state " << info->state
                << ", which this runoutd does not know; waiting" << std::endl;
    }
    return std::nullopt;
  }
  const std::string said = "Slurm job " + id + " ended " + info->state +
                           (info->reason.empty() || info->reason == "None" ? "" : " (" + info->reason + ")") +
                           (info->exit_code.empty() ? "" : ", exit code " + info->exit_code);
  switch (*fate) {
    case SlurmFate::kQueued:
    case SlurmFate::kRunning:
      (void)squeue_state;
      return std::nullopt;  // scontrol still sees it alive (squeue was a moment behind)
    case SlurmFate::kCompleted:
      end.how = AttemptEnd::How::kExited;
      end.exit_ok = true;
      end.reason = said;
      return end;
    case SlurmFate::kFailed:
      end.how = AttemptEnd::How::kFailed;
      end.reason = info->state.rfind("CANCELLED", 0) == 0 && !job.cancelled_by_us
                       ? said + ": cancelled outside runoutd (scancel by someone else, or an administrator)"
                       : said;
      return end;
    case SlurmFate::kLost:
      end.how = AttemptEnd::How::kLost;
      end.reason = said;
      return end;
  }
  return std::nullopt;
}

std::vector<AttemptEnd> SlurmBackend::poll() {
  std::vector<AttemptEnd> ended;
  const auto now = std::chrono::steady_clock::now();
  if (jobs_.empty() || now < next_poll_) return ended;
  next_poll_ = now + std::chrono::milliseconds(static_cast<long>(options_.poll_interval_s * 1000));
  // All of this user's jobs (a --jobs list with one id Slurm forgot makes squeue fail as a whole).
  auto listed =
      runCommand({options_.squeue, "--noheader", "--user=" + std::to_string(::getuid()), "--format=%i|%T|%r"},
                 kCommandTimeoutS);
  if (!listed || listed->exit_code != 0) {
    if (!squeue_failing_) {
      std::cerr << "runoutd: squeue failed (retrying every " << options_.poll_interval_s
                << " s; no job is judged meanwhile): "
                << (listed ? trim(listed->err) : listed.error().message) << std::endl;
    }
    squeue_failing_ = true;
    return ended;
  }
  if (squeue_failing_) std::cerr << "runoutd: squeue answers again" << std::endl;
  squeue_failing_ = false;
  std::map<std::string, std::string> state_of;
  std::istringstream lines(listed->out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string id, state;
    std::getline(fields, id, '|');
    std::getline(fields, state, '|');
    state_of[trim(id)] = trim(state);
  }
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    const auto seen = state_of.find(it->first);
    if (seen != state_of.end()) {
      const auto fate = slurmFate(seen->second);
      if (!fate || *fate == SlurmFate::kQueued || *fate == SlurmFate::kRunning) {
        ++it;
        continue;
      }
    }
    auto end = endOf(it->first, it->second, seen == state_of.end() ? "" : seen->second);
    if (!end) {
      ++it;
      continue;
    }
    ended.push_back(std::move(*end));
    id_by_identity_.erase(it->second.identity);
    it = jobs_.erase(it);
  }
  return ended;
}

void SlurmBackend::shutdown() {
  for (auto& [id, job] : jobs_) scancel(id);
  jobs_.clear();
  id_by_identity_.clear();
}

}  // namespace runout::runoutd
