#include "slurm_backend.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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

Result<std::string> SlurmBackend::writeSecret(const LaunchSpec& spec) {
  // The secret in a file only the service user reads: Slurm keeps a job's environment and script in its
  // state and shows the environment to `scontrol show job --details`, so neither may carry it.
  const std::string secret_path = spec.out_dir + "/worker.secret";
  const int fd = ::open(secret_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) return Error{ErrorCode::kIo, "cannot write " + secret_path, ""};
  const std::string line = spec.secret + "\n";
  const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
  ::close(fd);
  if (!ok) return Error{ErrorCode::kIo, "cannot write " + secret_path, ""};
  return secret_path;
}

std::string SlurmBackend::workerCommand(const LaunchSpec& spec, const std::string& secret_path) const {
  std::ostringstream interval;
  interval << spec.progress_interval_s;
  std::ostringstream cmd;
  cmd << "exec " << shellQuote(spec.worker_exe) << " --endpoint " << shellQuote(spec.worker_endpoint)
      << " --job-id " << shellQuote(spec.job_id) << " --attempt " << spec.attempt << " --config "
      << shellQuote(spec.config_path) << " --out-dir " << shellQuote(spec.out_dir)
      << " --progress-interval-s " << interval.str() << " --max-threads " << spec.threads << " --secret-file "
      << shellQuote(secret_path) << " >> " << shellQuote(spec.out_dir + "/worker.log") << " 2>&1";
  return cmd.str();
}

std::vector<std::string> SlurmBackend::commonArgs(int threads, long minutes) const {
  std::vector<std::string> argv = {options_.sbatch, "--parsable", "--ntasks=1",
                                   "--cpus-per-task=" + std::to_string(threads),
                                   "--time=" + std::to_string(minutes),
                                   // Slurm must not rerun it behind our back: a lost attempt is
                                   // requeued by runoutd as a new attempt with a new token, counted
                                   // against --max-attempts.
                                   "--no-requeue"};
  if (!options_.partition.empty()) argv.push_back("--partition=" + options_.partition);
  if (!options_.account.empty()) argv.push_back("--account=" + options_.account);
  if (!options_.qos.empty()) argv.push_back("--qos=" + options_.qos);
  argv.insert(argv.end(), options_.extra_args.begin(), options_.extra_args.end());
  return argv;
}

Result<std::string> SlurmBackend::submit(const std::vector<std::string>& argv) {
  auto out = runCommand(argv, kCommandTimeoutS);
  if (!out) return Error{out.error().code, "sbatch: " + out.error().message, ""};
  if (out->exit_code != 0) {
    return Error{ErrorCode::kUnavailable,
                 "sbatch refused the job (exit " + std::to_string(out->exit_code) + "): " + trim(out->err),
                 ""};
  }
  // --parsable: "ID" or "ID;CLUSTER" (for an array, the array's id).
  std::string id = trim(out->out);
  if (const auto semi = id.find(';'); semi != std::string::npos) id = id.substr(0, semi);
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    return Error{ErrorCode::kInternal, "sbatch printed no job id: " + trim(out->out), ""};
  }
  return id;
}

Result<std::string> SlurmBackend::launch(const LaunchSpec& spec) {
  auto secret_path = writeSecret(spec);
  if (!secret_path) return secret_path.error();
  std::ostringstream script;
  script << "#!/bin/sh\n# runoutd: job " << spec.job_id << ", attempt " << spec.attempt << "\n"
         << workerCommand(spec, *secret_path) << "\n";
  const std::string script_path = spec.out_dir + "/slurm-job.sh";
  if (auto w = pipeline::writeFileAtomic(script_path, script.str()); !w) return w.error();
  ::chmod(script_path.c_str(), 0700);
  const long minutes = slurmTimeLimitMinutes(spec.time_limit_s, options_.time_limit_factor,
                                             options_.min_time_limit_min, spec.max_time_limit_s / 60.0);
  std::vector<std::string> argv = commonArgs(spec.threads, minutes);
  argv.push_back("--job-name=runout-" + spec.job_id + "-" + std::to_string(spec.attempt));
  argv.push_back("--chdir=" + spec.out_dir);
  argv.push_back("--output=" + spec.out_dir + "/slurm-%j.out");
  argv.push_back(script_path);
  auto id = submit(argv);
  if (!id) return id.error();
  jobs_[*id] = Job{spec.identity, false, false, ""};
  id_by_identity_[spec.identity] = *id;
  return "slurm " + *id;
}

std::vector<Result<std::string>> SlurmBackend::launchMany(const std::vector<LaunchSpec>& specs) {
  std::vector<std::optional<Result<std::string>>> out(specs.size());
  // Groups in order of their first spec; a group is one sweep at one thread count (an array's tasks
  // share its --cpus-per-task).
  std::vector<std::pair<std::string, std::vector<std::size_t>>> groups;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (!options_.arrays || specs[i].group.empty()) continue;
    const std::string key = specs[i].group + "/" + std::to_string(specs[i].threads);
    auto g = std::find_if(groups.begin(), groups.end(), [&](const auto& e) { return e.first == key; });
    if (g == groups.end()) {
      groups.emplace_back(key, std::vector<std::size_t>{});
      g = groups.end() - 1;
    }
    g->second.push_back(i);
  }
  for (const auto& [key, members] : groups) {
    if (members.size() < 2) continue;  // one point alone: a plain job
    std::vector<const LaunchSpec*> group;
    for (std::size_t i : members) group.push_back(&specs[i]);
    auto handles = launchArray(group);
    for (std::size_t k = 0; k < members.size(); ++k) out[members[k]] = std::move(handles[k]);
  }
  std::vector<Result<std::string>> results;
  results.reserve(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    results.push_back(out[i] ? std::move(*out[i]) : launch(specs[i]));
  }
  return results;
}

std::vector<Result<std::string>> SlurmBackend::launchArray(const std::vector<const LaunchSpec*>& specs) {
  auto all = [&](const Error& e) {
    return std::vector<Result<std::string>>(specs.size(), Result<std::string>(e));
  };
  // Task i runs the i-th attempt: a `case` in the one script sbatch submits. Why in the script and not a
  // manifest file the task reads: sbatch copies the script into Slurm's own state at submission, so the
  // mapping is fixed then and cannot go missing or change on the shared folder before a task starts
  // (an array's tasks may start hours apart), and no parser runs on the node.
  std::ostringstream script;
  script
      << "#!/bin/sh\n# runoutd: sweep " << specs.front()->group << ", " << specs.size()
      << " first attempts as one array; task i runs the job on branch i\ncase \"$SLURM_ARRAY_TASK_ID\" in\n";
  long minutes = 1;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    auto secret_path = writeSecret(*specs[i]);
    if (!secret_path) return all(secret_path.error());
    script << "  " << i << ") " << workerCommand(*specs[i], *secret_path) << " ;;\n";
    // One --time for all tasks: the longest point's.
    minutes = std::max(minutes,
                       slurmTimeLimitMinutes(specs[i]->time_limit_s, options_.time_limit_factor,
                                             options_.min_time_limit_min, specs[i]->max_time_limit_s / 60.0));
  }
  script << "  *) echo \"runoutd: no job for array task $SLURM_ARRAY_TASK_ID\" >&2; exit 2 ;;\nesac\n";
  // The script and Slurm's own output of every task lie in the first task's folder (an array has one
  // --chdir and one --output pattern); each worker writes its own log into its own attempt's folder.
  const std::string first_dir = specs.front()->out_dir;
  const std::string script_path = first_dir + "/slurm-array.sh";
  if (auto w = pipeline::writeFileAtomic(script_path, script.str()); !w) return all(w.error());
  ::chmod(script_path.c_str(), 0700);
  std::vector<std::string> argv = commonArgs(specs.front()->threads, minutes);
  std::string array = "--array=0-" + std::to_string(specs.size() - 1);
  if (options_.array_throttle > 0) array += "%" + std::to_string(options_.array_throttle);
  argv.push_back(array);
  argv.push_back("--job-name=runout-" + specs.front()->group);
  argv.push_back("--chdir=" + first_dir);
  argv.push_back("--output=" + first_dir + "/slurm-%A_%a.out");
  argv.push_back(script_path);
  auto id = submit(argv);
  if (!id) return all(id.error());
  std::vector<Result<std::string>> handles;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const std::string task = *id + "_" + std::to_string(i);
    jobs_[task] = Job{specs[i]->identity, false, false, *id};
    id_by_identity_[specs[i]->identity] = task;
    handles.push_back("slurm " + task);
  }
  std::cerr << "runoutd: sweep " << specs.front()->group << ": " << specs.size()
            << " jobs submitted as Slurm array " << *id << std::endl;
  return handles;
}

void SlurmBackend::scancel(const std::vector<std::string>& slurm_ids) {
  if (slurm_ids.empty()) return;
  std::vector<std::string> argv = {options_.scancel};
  argv.insert(argv.end(), slurm_ids.begin(), slurm_ids.end());
  auto out = runCommand(argv, kCommandTimeoutS);
  // A job that ended a moment ago is no failure to report.
  if (out && out->exit_code != 0 && out->err.find("already completing or completed") != std::string::npos)
    return;
  if (!out || out->exit_code != 0) {
    std::cerr << "runoutd: scancel";
    for (const auto& id : slurm_ids) std::cerr << " " << id;
    std::cerr << " failed: " << (out ? trim(out->err) : out.error().message) << std::endl;
  }
}

void SlurmBackend::flushScancels() {
  std::vector<std::string> ids;
  std::map<std::string, bool> whole;  // array -> every task still held is cancelled by us
  for (const auto& [id, job] : jobs_) {
    if (job.array.empty()) continue;
    auto [it, fresh] = whole.emplace(job.array, true);
    it->second = it->second && job.cancelled_by_us;
  }
  for (auto& [id, job] : jobs_) {
    if (!job.to_scancel) continue;
    job.to_scancel = false;
    if (!job.array.empty() && whole[job.array]) {
      if (std::find(ids.begin(), ids.end(), job.array) == ids.end()) {
        ids.push_back(job.array);
        std::cerr << "runoutd: scancel " << job.array << ": every task of the array still held is cancelled"
                  << std::endl;
      }
      continue;
    }
    ids.push_back(id);
  }
  scancel(ids);
}

void SlurmBackend::cancel(const std::string& identity, bool connected) {
  const auto it = id_by_identity_.find(identity);
  if (it == id_by_identity_.end()) return;
  Job& job = jobs_[it->second];
  job.cancelled_by_us = true;
  if (!connected) job.to_scancel = true;
}

void SlurmBackend::kill(const std::string& identity) {
  const auto it = id_by_identity_.find(identity);
  if (it == id_by_identity_.end()) return;
  Job& job = jobs_[it->second];
  job.cancelled_by_us = true;
  job.to_scancel = true;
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
  flushScancels();  // the cancels and kills of this loop turn, at once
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
  // A plain job or a started array task is one line ("124", "123_4"); an array's tasks that have not
  // started share one ("123_[5-19%4]"), looked up by range.
  std::map<std::string, std::string> state_of;
  std::vector<std::pair<SqueueId, std::string>> pending_ranges;
  std::istringstream lines(listed->out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string id, state;
    std::getline(fields, id, '|');
    std::getline(fields, state, '|');
    const auto parsed = parseSqueueId(id);
    if (parsed && parsed->tasks.size() == 1 && parsed->tasks[0].first == parsed->tasks[0].second &&
        id.find('[') == std::string::npos) {
      state_of[trim(id)] = trim(state);
    } else if (parsed && !parsed->tasks.empty()) {
      pending_ranges.emplace_back(*parsed, trim(state));
    } else {
      state_of[trim(id)] = trim(state);
    }
  }
  auto stateOf = [&](const std::string& id, const Job& job) -> std::optional<std::string> {
    if (const auto s = state_of.find(id); s != state_of.end()) return s->second;
    if (job.array.empty()) return std::nullopt;
    const long task = std::stol(id.substr(job.array.size() + 1));
    for (const auto& [range, state] : pending_ranges) {
      if (range.holds(job.array, task)) return state;
    }
    return std::nullopt;
  };
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    const auto seen = stateOf(it->first, it->second);
    if (seen) {
      const auto fate = slurmFate(*seen);
      if (!fate || *fate == SlurmFate::kQueued || *fate == SlurmFate::kRunning) {
        ++it;
        continue;
      }
    }
    auto end = endOf(it->first, it->second, seen.value_or(""));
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
  for (auto& [id, job] : jobs_) {
    job.cancelled_by_us = true;
    job.to_scancel = true;
  }
  flushScancels();
  jobs_.clear();
  id_by_identity_.clear();
}

}  // namespace runout::runoutd
