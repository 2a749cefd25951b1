// The scheduler half of runoutd (server_impl.h): claims PENDING jobs into free slots, runs each in a
// runout-worker process, takes the workers' progress and results, and turns their ends (done message,
// exit, kill) into job states. docs/server.md states the policies.
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>
#include <zmq_addon.hpp>

#include "pipeline/column_job.h"
#include "server/runoutd/process.h"
#include "server/runoutd/worker_auth.h"
#include "server/runoutd/worker_protocol.h"
#include "server_impl.h"

namespace runout::runoutd {

namespace fs = std::filesystem;

void ServerImpl::schedule() {
  schedule_needed_ = false;
  auto active = [&] {
    int n = 0;
    for (const auto& [pid, w] : workers_by_pid_) n += w.finalized ? 0 : 1;
    return n;
  };
  if (active() < options_.jobs && !diskHasRoom()) return;  // settle.cpp; retried once a second
  while (active() < options_.jobs) {
    auto claimed = claimFair();  // fair_queue.cpp: round-robin over users, running quota
    if (!claimed) return;
    launch(*claimed);
  }
}

// Each running job's share of the machine's cores: jobs x threads <= cores (docs/server.md, "Cores"), at
// least one thread per job. std::thread::hardware_concurrency counts the cores this process may use.
namespace {
int threadsPerJob(int jobs) {
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  return std::max(1, cores / std::max(1, jobs));
}
}  // namespace

void ServerImpl::launch(const store::JobRecord& job) {
  book_.clearProgress(job.id);
  emitState(job);
  Worker w;
  w.job_id = job.id;
  w.user = job.user;
  w.attempt = job.attempts;
  w.identity = workerIdentity(job.id, job.attempts);
  w.started_ms = job.started_ms.value_or(unixMs());
  const std::string dir = runDir(job.id);
  std::error_code ec;
  fs::create_directories(dir, ec);
  fs::remove(fs::path(dir) / "summary.json", ec);  // a stale one must never pass for this attempt's
  auto fail = [&](const std::string& reason) {
    auto failed = store_.markFailed(job.id, reason);
    if (failed) {
      emitState(*failed);
    } else {
      const std::string id = job.id;
      settleLater(
          id, [this, id, reason] { return store_.markFailed(id, reason); }, reason, failed.error());
    }
  };
  const std::string config_path = dir + "/config.json";
  if (auto wr = pipeline::writeFileAtomic(config_path, job.config_json + "\n"); !wr) {
    fail(wr.error().message);
    return;
  }
  auto secret = newWorkerSecret();
  if (!secret) {
    fail(secret.error().message);
    return;
  }
  w.secret = *secret;
  std::ostringstream interval;
  interval << options_.progress_interval_s;
  w.memory_limit_bytes = workerMemoryLimit(job.config_json, options_.max_job_memory_bytes);
  if (options_.max_job_wall_s > 0) {
    w.wall_deadline =
        Clock::now() + std::chrono::milliseconds(static_cast<std::int64_t>(options_.max_job_wall_s * 1000));
  }
  auto pid = spawnProcess(
      options_.worker_exe,
      {"--endpoint", worker_endpoint_, "--job-id", job.id, "--attempt", std::to_string(job.attempts),
       "--config", config_path, "--out-dir", dir, "--progress-interval-s", interval.str(), "--max-threads",
       std::to_string(threadsPerJob(options_.jobs))},
      dir + "/worker.log", {std::string(kWorkerSecretEnv) + "=" + w.secret}, w.memory_limit_bytes);
  if (!pid) {
    fail("cannot start worker: " + pid.error().message);
    return;
  }
  w.pid = *pid;
  pid_by_identity_[w.identity] = w.pid;
  workers_by_pid_[w.pid] = w;
}

void ServerImpl::onWorkerMessage(std::vector<zmq::message_t>& parts) {
  if (parts.size() != 3 || sendable(parts[1]) != kWorkerSignature) return;
  const auto msg = decodeWorkerMessage(sendable(parts[2]));
  if (!msg) return;
  const auto pid_it = pid_by_identity_.find(workerIdentity(msg->job_id, msg->attempt));
  if (pid_it == pid_by_identity_.end()) return;  // an older attempt, or a stranger
  auto w_it = workers_by_pid_.find(pid_it->second);
  if (w_it == workers_by_pid_.end()) return;
  Worker& w = w_it->second;
  if (!acceptWorkerPeer(w, sendable(parts[0]), *msg)) return;
  if (w.finalized) return;
  switch (msg->kind) {
    case WorkerMessage::Kind::kReady:
      break;
    case WorkerMessage::Kind::kProgress: {
      book_.setProgress(w.job_id, msg->progress);
      // At most 2 progress events per second per job (PROTOCOL.md 5.6); the record keeps the newest.
      if (w.last_event && Clock::now() - *w.last_event < std::chrono::milliseconds(500)) break;
      w.last_event = Clock::now();
      auto job = store_.get(w.job_id, w.user);
      if (!job) break;
      book_.bump(*job);
      emitEvent(*job, proto::EventKind::kProgress);
      break;
    }
    case WorkerMessage::Kind::kDone:
      finishFromDone(w, *msg);
      break;
  }
}

void ServerImpl::finishFromDone(Worker& w, const WorkerMessage& done) {
  if (done.status == "at_rest" || done.status == "time_limit") {
    complete(w, done.summary);
  } else if (done.status == "cancelled" || w.cancel_requested) {
    cancelJob(w);
  } else {
    failJob(w, done.message.empty() ? "run ended with status " + done.status : done.message);
  }
  // It exits on its own; if it hangs, it is killed.
  if (!w.kill_at) w.kill_at = Clock::now() + std::chrono::seconds(5);
}

void ServerImpl::finishFromExit(Worker& w, int wait_status) {
  if (w.finalized) return;
  if (w.cancel_requested) {
    cancelJob(w);
    return;
  }
  if (!w.limit_reason.empty()) {
    failJob(w, w.limit_reason);
    return;
  }
  // Exit 0 without a done message seen (it may have been lost with the connection): the summary on
  // disk, written last by the pipeline, is the proof of a finished run.
  if (WIFEXITED(wait_status) && WEXITSTATUS(wait_status) == 0) {
    std::ifstream in(runDir(w.job_id) + "/summary.json");
    const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
    if (summary.is_object()) {
      WorkerMessage done;
      done.status = summary.value("status", "");
      done.message = summary.value("message", "");
      done.summary = summary;
      finishFromDone(w, done);
      return;
    }
  }
  std::string reason = describeExit(wait_status);
  // An allocation past RLIMIT_AS that C code does not survive ends in abort or a fault; say so then (a
  // SIGKILL is someone's kill, not the limit).
  const int sig = WIFSIGNALED(wait_status) ? WTERMSIG(wait_status) : 0;
  if (w.memory_limit_bytes > 0 && (sig == SIGABRT || sig == SIGSEGV || sig == SIGBUS)) {
    reason += " (its memory limit was " + std::to_string(w.memory_limit_bytes >> 20) +
              " MiB, --max-job-memory-bytes; a run past it ends so)";
  }
  failJob(w, reason);
}

void ServerImpl::complete(Worker& w, const nlohmann::json& summary) {
  w.finalized = true;
  const std::string dir = runDir(w.job_id);
  auto job = store_.get(w.job_id, w.user);
  nlohmann::json manifest;
  manifest["job_id"] = w.job_id;
  manifest["user"] = w.user;
  manifest["server_version"] = std::string("runoutd ") + RUNOUT_VERSION;
  manifest["engine_version"] = handler_->config().engine_version;
  manifest["host"] = host_;
  manifest["worker_pid"] = w.pid;
  manifest["attempt"] = w.attempt;
  if (job) {
    manifest["config_hash"] = job->config_hash;
    const auto config = nlohmann::json::parse(job->config_json, nullptr, false);
    manifest["seed"] =
        config.is_object() && config.contains("seed") ? config["seed"] : nlohmann::json(nullptr);
    manifest["created_at"] = proto::formatTimestamp(job->created_ms);
  }
  manifest["started_at"] = proto::formatTimestamp(w.started_ms);
  const std::int64_t finished = unixMs();
  manifest["finished_at"] = proto::formatTimestamp(finished);
  manifest["wall_s"] = static_cast<double>(finished - w.started_ms) / 1000.0;
  manifest["run_wall_s"] =
      summary.is_object() && summary.contains("wall_s") ? summary["wall_s"] : nlohmann::json(nullptr);
  manifest["run_status"] = summary.is_object() ? summary.value("status", "") : "";
  if (auto wr = pipeline::writeFileAtomic(dir + "/manifest.json", manifest.dump(2) + "\n"); !wr) {
    failJob(w, "cannot write the manifest: " + wr.error().message);
    return;
  }
  const std::string summary_text = summary.is_object() ? summary.dump() : "{}";
  auto done = store_.markCompleted(w.job_id, summary_text, dir);
  if (!done) {
    const std::string id = w.job_id;
    settleLater(
        id, [this, id, summary_text, dir] { return store_.markCompleted(id, summary_text, dir); },
        "the run finished but its completion could not be recorded", done.error());
    return;
  }
  proto::Progress final_progress = book_.progress(*done);
  final_progress.fraction = 1.0;
  final_progress.eta_s = 0.0;
  if (summary.is_object() && summary.contains("end_time_s") && summary["end_time_s"].is_number()) {
    final_progress.time_s = summary["end_time_s"].get<double>();
  }
  if (summary.is_object() && summary.contains("final_kinetic_J") && summary["final_kinetic_J"].is_number()) {
    final_progress.kinetic_energy_J = summary["final_kinetic_J"].get<double>();
  }
  book_.setProgress(w.job_id, final_progress);
  emitState(*done);
  schedule_needed_ = true;
}

void ServerImpl::failJob(Worker& w, const std::string& reason) {
  w.finalized = true;
  auto failed = store_.markFailed(w.job_id, reason);
  if (!failed) {
    const std::string id = w.job_id;
    settleLater(
        id, [this, id, reason] { return store_.markFailed(id, reason); }, reason, failed.error());
    return;
  }
  emitState(*failed);
  schedule_needed_ = true;
}

void ServerImpl::cancelJob(Worker& w) {
  w.finalized = true;
  auto cancelled = store_.markCancelled(w.job_id);
  if (!cancelled) {
    const std::string id = w.job_id;
    settleLater(
        id, [this, id] { return store_.markCancelled(id); },
        "cancelled, but the cancel could not be recorded", cancelled.error());
    return;
  }
  emitState(*cancelled);
  schedule_needed_ = true;
}

void ServerImpl::reap() {
  for (;;) {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) return;
    auto it = workers_by_pid_.find(pid);
    if (it == workers_by_pid_.end()) continue;
    // Messages it sent just before exiting may still be queued: take them first.
    for (;;) {
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(workers_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
      onWorkerMessage(parts);
    }
    finishFromExit(it->second, status);
    pid_by_identity_.erase(it->second.identity);
    workers_by_pid_.erase(it);
    schedule_needed_ = true;
  }
}

void ServerImpl::killOverdue() {
  const auto now = Clock::now();
  for (auto& [pid, w] : workers_by_pid_) {
    if (w.wall_deadline && now >= *w.wall_deadline && !w.finalized) {
      std::ostringstream reason;
      reason << "the job ran longer than the wall-time limit of " << options_.max_job_wall_s
             << " s (--max-job-wall-s) and was stopped";
      w.limit_reason = reason.str();
      w.wall_deadline.reset();
      ::kill(pid, SIGKILL);
      continue;
    }
    if (w.kill_at && now >= *w.kill_at) {
      ::kill(pid, SIGKILL);
      w.kill_at.reset();
    }
  }
}

}  // namespace runout::runoutd
