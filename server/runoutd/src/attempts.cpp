// The life of a job attempt (server_impl.h), the same for every backend: claims PENDING jobs into the
// backend's free slots (through the Scheduler), starts each attempt's worker through the Backend, takes
// the workers' progress and results over the worker channel, and turns their ends (done message, the
// backend's report of an exit or a lost job, a limit's kill) into job states. docs/server.md states the
// policies.
#include <signal.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <zmq_addon.hpp>

#include "pipeline/column_job.h"
#include "proto/column_config.h"
#include "server/runoutd/remote_protocol.h"
#include "server/runoutd/worker_auth.h"
#include "server/runoutd/worker_protocol.h"
#include "server_impl.h"

namespace runout::runoutd {

namespace fs = std::filesystem;

namespace {
// How long past --max-job-wall-s runoutd waits for a remote worker to stop an attempt itself (it checks
// its limit every 0.2 s, then reports done): a slow step, the done message's trip and a loaded host fit
// in it; past it the worker is told to stop and the job fails here.
constexpr double kRemoteWallGraceS = 5;
}  // namespace

int ServerImpl::activeAttempts() const {
  int n = 0;
  for (const auto& [id, w] : attempts_) n += w.finalized ? 0 : 1;
  return n;
}

void ServerImpl::schedule() {
  schedule_needed_ = false;
  const int slots = backend_->slots();                     // local: --jobs; Slurm: max_jobs of its config
  if (activeAttempts() < slots && !diskHasRoom()) return;  // settle.cpp; retried once a second
  // A backend whose launch is a command (sbatch: tens to hundreds of ms) starts a few submissions per
  // loop turn, so worker messages and client requests are served in between: 100 sbatch calls in one go
  // held the loop for 30 s on the test machine (bench/backends_bench.sh) and delayed every first progress
  // report by it. A submission is a group: a sweep's first attempts claimed in this turn go as one
  // (Slurm: one `sbatch --array`), so a sweep of 100 is one submission, not 25 turns of 4.
  const int per_turn = backend_->submissionsPerTurn();
  std::vector<Attempt> batch;
  std::vector<LaunchSpec> specs;
  std::set<std::string> submissions;  // groups (a sweep) and single attempts (their identity)
  std::unordered_map<std::string, int> running;
  for (const auto& [id, w] : attempts_) running[w.user] += w.finalized ? 0 : 1;
  while (activeAttempts() + static_cast<int>(batch.size()) < slots) {
    if (per_turn > 0 && static_cast<int>(submissions.size()) >= per_turn) {
      schedule_needed_ = true;
      break;
    }
    auto claimed = scheduler_->claim(running, std::string(backend_->name()) + "@" + host_);
    if (!claimed) break;
    auto prepared = prepareLaunch(*claimed);
    if (!prepared) continue;
    ++running[claimed->user];
    submissions.insert(prepared->second.group.empty() ? prepared->second.identity : prepared->second.group);
    batch.push_back(std::move(prepared->first));
    specs.push_back(std::move(prepared->second));
  }
  if (batch.empty()) return;
  auto handles = backend_->launchMany(specs);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    Attempt& w = batch[i];
    if (i >= handles.size() || !handles[i]) {
      failLaunch(w.job_id, i < handles.size() ? handles[i].error().message : "the backend did not start it");
      continue;
    }
    w.handle = *handles[i];
    if (backend_->name() == "local" && w.handle.rfind("pid ", 0) == 0)
      w.worker_pid = std::stoll(w.handle.substr(4));
    const std::string identity = w.identity;
    attempts_[identity] = std::move(w);
  }
}

void ServerImpl::failLaunch(const std::string& job_id, const std::string& reason) {
  book_.setQueued(job_id, false);
  auto failed = store_.markFailed(job_id, reason);
  if (failed) {
    emitState(*failed);
  } else {
    settleLater(
        job_id, [this, job_id, reason] { return store_.markFailed(job_id, reason); }, reason, failed.error());
  }
}

// Each running job's share of the machine's cores: jobs x threads <= cores (docs/server.md, "Cores"), at
// least one thread per job. std::thread::hardware_concurrency counts the cores this process may use.
// A Slurm job gets the cores its config asks for (--cpus-per-task), 1 when it asks for "all" (0).
namespace {
int threadsPerJob(int jobs) {
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  return std::max(1, cores / std::max(1, jobs));
}

// The estimated wall time of a run on `threads` cores [s], for a backend's time limit: grains x steps x
// the cost of one grain-step. Steps from the time step the engine picks (dt = dt_safety sqrt(m / k_n)
// with m the mass of a sphere of diameter d) over settle_s + t_max_s. An upper-end estimate the Slurm
// backend multiplies by its time_limit_factor; nothing else relies on it.
double estimatedWallS(const proto::ColumnConfig& c, int threads, double grain_step_s) {
  const double pi = 3.14159265358979323846;
  const double mass = c.density_kg_m3 * pi / 6.0 * c.d_m * c.d_m * c.d_m;
  const double dt = c.dt_safety * std::sqrt(mass / c.k_n_N_m);
  const double steps = dt > 0 ? (c.settle_s + c.t_max_s) / dt : 0.0;
  return proto::estimatedGrains(c) * steps * grain_step_s / std::max(1, threads);
}
}  // namespace

std::optional<std::pair<Attempt, LaunchSpec>> ServerImpl::prepareLaunch(const store::JobRecord& job) {
  book_.clearProgress(job.id);
  const bool local = backend_->name() == "local";
  // A backend with a queue of its own (Slurm) shows the job PENDING until its worker reports.
  if (!local) book_.setQueued(job.id, true);
  emitState(job);
  Attempt w;
  w.job_id = job.id;
  w.user = job.user;
  w.attempt = job.attempts;
  w.identity = workerIdentity(job.id, job.attempts);
  w.started_ms = job.started_ms.value_or(unixMs());
  w.config_hash = job.config_hash;
  w.created_ms = job.created_ms;
  // Each Slurm attempt has its own folder: a lost attempt's worker may still be writing on a node that
  // stopped answering while the next attempt runs. A remote attempt's files arrive in a folder of its
  // own too (runs/<id>/.upload-<n>) and move into the job folder when its done message is taken, so the
  // job folder looks as after a local run and a lost attempt's half upload never mixes with the next's.
  const std::string dir = runDir(job.id);
  const bool remote = backend_->uploads();
  w.out_dir = local || remote ? dir : dir + "/attempt-" + std::to_string(job.attempts);
  std::error_code ec;
  fs::create_directories(w.out_dir, ec);
  if (remote) {
    const RemoteOptions ro = backend_->remoteOptions();
    UploadLimits limits;
    limits.max_chunk_bytes = ro.max_chunk_bytes;
    limits.max_files = ro.max_files;
    limits.max_total_bytes = ro.max_job_output_bytes;
    w.upload = std::make_unique<UploadReceiver>(dir + "/.upload-" + std::to_string(job.attempts), limits);
    w.upload->discard();  // a folder left by a server killed mid-upload
  }
  fs::remove(fs::path(w.out_dir) / "summary.json", ec);  // a stale one must never pass for this attempt's
  const std::string config_path = dir + "/config.json";
  if (auto wr = pipeline::writeFileAtomic(config_path, job.config_json + "\n"); !wr) {
    failLaunch(job.id, wr.error().message);
    return std::nullopt;
  }
  auto secret = newWorkerSecret();
  if (!secret) {
    failLaunch(job.id, secret.error().message);
    return std::nullopt;
  }
  w.secret = *secret;
  // The config is decoded once, here: its seed for the manifest, its size for the limits.
  const auto config = proto::decodeColumnConfig(job.config_json);
  double grains = 0.0;
  LaunchSpec spec;
  spec.threads = local ? threadsPerJob(options_.jobs) : 1;
  if (config) {
    w.seed = config->seed;
    grains = proto::estimatedGrains(*config);
    if (!local && config->threads > 0) spec.threads = config->threads;
    // A remote worker gives a config asking for every core (0) all of its own.
    if (remote) spec.threads = config->threads;
    spec.time_limit_s = estimatedWallS(*config, spec.threads, options_.slurm.grain_step_s);
  }
  w.memory_limit_bytes = workerMemoryLimit(grains, options_.max_job_memory_bytes);
  // A backend with a queue enforces the limit itself (Slurm's --time): its clock starts when the job
  // does, not when it was queued.
  if (local && options_.max_job_wall_s > 0) {
    w.wall_deadline =
        Clock::now() + std::chrono::milliseconds(static_cast<std::int64_t>(options_.max_job_wall_s * 1000));
  }
  spec.job_id = job.id;
  spec.attempt = job.attempts;
  spec.identity = w.identity;
  spec.worker_exe = options_.worker_exe;
  spec.worker_endpoint = worker_endpoint_;
  spec.config_path = config_path;
  spec.out_dir = w.out_dir;
  spec.secret = w.secret;
  spec.progress_interval_s = options_.progress_interval_s;
  spec.memory_limit = local ? w.memory_limit_bytes : 0;
  spec.max_time_limit_s = options_.max_job_wall_s;
  // Only a first attempt joins its sweep's group: a requeued one is submitted alone.
  if (job.sweep_id && job.attempts == 1) spec.group = *job.sweep_id;
  return std::make_pair(std::move(w), std::move(spec));
}

void ServerImpl::onWorkerMessage(std::vector<zmq::message_t>& parts) {
  // routing id, signature, JSON; an upload chunk has its bytes as a fourth frame.
  if ((parts.size() != 3 && parts.size() != 4) || sendable(parts[1]) != kWorkerSignature) return;
  const std::string peer = sendable(parts[0]);
  backend_->heardFrom(peer);
  auto msg = decodeWorkerMessage(sendable(parts[2]));
  if (!msg) {
    if (const auto control = decodeRemoteControl(sendable(parts[2])); control && backend_->uploads()) {
      backend_->onControl(peer, *control);
    }
    return;
  }
  if ((parts.size() == 4) != (msg->kind == WorkerMessage::Kind::kChunk)) return;
  if (parts.size() == 4) msg->data = sendable(parts[3]);
  const auto it = attempts_.find(workerIdentity(msg->job_id, msg->attempt));
  if (it == attempts_.end()) {
    // An older attempt (a requeued job's first worker, heard again after it was given up), or a stranger.
    if (backend_->uploads()) dropWorkerMessage(peer, *msg, "no such running attempt (requeued, or ended)");
    return;
  }
  Attempt& w = it->second;
  if (!acceptWorkerPeer(w, peer, *msg)) return;
  if (w.finalized) {
    // A remote worker that did not get the ack of its done sends it again: the ack again.
    if (msg->kind == WorkerMessage::Kind::kDone && w.upload) {
      ServerMessage ack;
      ack.kind = ServerMessage::Kind::kAck;
      ack.job_id = w.job_id;
      ack.attempt = w.attempt;
      ack.done = true;
      sendToWorker(peer, encodeServerMessage(ack));
    }
    return;
  }
  if (!w.connected) {
    w.connected = true;
    // A remote attempt's wall clock starts when its worker took it (its first message), as the worker's
    // own does; a local one's at its start (launch), a Slurm one's is Slurm's --time.
    if (w.upload && options_.max_job_wall_s > 0) {
      w.wall_deadline = Clock::now() + std::chrono::milliseconds(static_cast<std::int64_t>(
                                           (options_.max_job_wall_s + kRemoteWallGraceS) * 1000));
    }
    // Out of the backend's queue: the job shows RUNNING now.
    if (book_.queued(w.job_id)) {
      book_.setQueued(w.job_id, false);
      if (auto job = store_.get(w.job_id, w.user)) emitState(*job);
    }
  }
  switch (msg->kind) {
    case WorkerMessage::Kind::kReady:
      if (msg->pid > 0) w.worker_pid = msg->pid;
      if (!msg->host.empty()) w.worker_host = msg->host;
      if (w.upload && !msg->host.empty()) w.handle = "remote worker " + msg->host;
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
      if (w.upload) {
        finishRemoteDone(w, *msg);
      } else {
        finishFromDone(w, *msg);
      }
      break;
    case WorkerMessage::Kind::kChunk:
    case WorkerMessage::Kind::kFileEnd:
      if (w.upload) onUpload(w, *msg);
      break;
  }
}

void ServerImpl::onUpload(Attempt& w, const WorkerMessage& msg) {
  auto ack = msg.kind == WorkerMessage::Kind::kChunk
                 ? w.upload->chunk(msg.file, msg.offset, msg.data, msg.sha256)
                 : w.upload->finish(msg.file, msg.size, msg.sha256);
  ServerMessage reply;
  reply.job_id = w.job_id;
  reply.attempt = w.attempt;
  if (!ack) {
    // Past a bound (or a name that is not a plain file name): the job fails, the worker is told to stop,
    // and what it sent is removed.
    reply.kind = ServerMessage::Kind::kRefused;
    reply.message = ack.error().message;
    sendToWorker(w.peer, encodeServerMessage(reply));
    w.upload->discard();
    failJob(w, "remote worker " + w.worker_host + ": " + ack.error().message);
    backend_->kill(w.identity);
    return;
  }
  reply.kind = ServerMessage::Kind::kAck;
  reply.file = msg.file;
  reply.offset = ack->offset;
  reply.committed = ack->committed;
  sendToWorker(w.peer, encodeServerMessage(reply));
}

void ServerImpl::finishRemoteDone(Attempt& w, const WorkerMessage& done) {
  const bool finished_run = done.status == "at_rest" || done.status == "time_limit";
  if (!done.files.empty() || finished_run) {
    // Its files first: every file it names must have arrived whole, then they move into the job folder,
    // and only then is the job COMPLETED (`runout result` lists them at once).
    if (!w.upload->allCommitted(done.files)) {
      failJob(w, "remote worker " + w.worker_host + " reported its run done before all of its files " +
                     "had arrived checked (" + std::to_string(done.files.size()) + " named)");
    } else if (auto moved = w.upload->moveInto(runDir(w.job_id), done.files); !moved) {
      failJob(w, moved.error().message);
    }
  }
  if (!w.finalized) finishFromDone(w, done);
  w.kill_at.reset();  // nothing to kill: the backend ends the attempt now
  ServerMessage ack;
  ack.kind = ServerMessage::Kind::kAck;
  ack.job_id = w.job_id;
  ack.attempt = w.attempt;
  ack.done = true;
  sendToWorker(w.peer, encodeServerMessage(ack));
  backend_->finished(w.identity);
}

void ServerImpl::finishFromDone(Attempt& w, const WorkerMessage& done) {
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

void ServerImpl::finishFromEnd(Attempt& w, const AttemptEnd& end) {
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
  if (end.how == AttemptEnd::How::kExited && end.exit_ok) {
    std::ifstream in(w.out_dir + "/summary.json");
    const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
    if (summary.is_object()) {
      WorkerMessage done;
      done.status = summary.value("status", "");
      done.message = summary.value("message", "");
      done.summary = summary;
      finishFromDone(w, done);
      return;
    }
    if (backend_->name() != "local") {
      failJob(w, end.reason + " without a final report (no done message, no summary.json)");
      return;
    }
  }
  if (end.how == AttemptEnd::How::kLost) {
    requeueJob(w, end.reason);
    return;
  }
  std::string reason = end.reason;
  // An allocation past RLIMIT_AS that C code does not survive ends in abort or a fault; say so then (a
  // SIGKILL is someone's kill, not the limit).
  const int sig = end.signal;
  if (w.memory_limit_bytes > 0 && (sig == SIGABRT || sig == SIGSEGV || sig == SIGBUS)) {
    reason += " (its memory limit was " + std::to_string(w.memory_limit_bytes >> 20) +
              " MiB, --max-job-memory-bytes; a run past it ends so)";
  }
  failJob(w, reason);
}

void ServerImpl::complete(Attempt& w, const nlohmann::json& summary) {
  w.finalized = true;
  nlohmann::json manifest;
  manifest["job_id"] = w.job_id;
  manifest["user"] = w.user;
  manifest["server_version"] = std::string("runoutd ") + RUNOUT_VERSION;
  manifest["engine_version"] = handler_->config().engine_version;
  manifest["host"] = w.worker_host.empty() ? host_ : w.worker_host;
  manifest["backend"] = backend_->name();
  manifest["backend_job"] = w.handle;
  manifest["worker_pid"] = w.worker_pid;
  manifest["attempt"] = w.attempt;
  manifest["config_hash"] = w.config_hash;
  manifest["seed"] = w.seed;
  manifest["created_at"] = proto::formatTimestamp(w.created_ms);
  manifest["started_at"] = proto::formatTimestamp(w.started_ms);
  const std::int64_t finished = unixMs();
  manifest["finished_at"] = proto::formatTimestamp(finished);
  manifest["wall_s"] = static_cast<double>(finished - w.started_ms) / 1000.0;
  manifest["run_wall_s"] =
      summary.is_object() && summary.contains("wall_s") ? summary["wall_s"] : nlohmann::json(nullptr);
  manifest["run_status"] = summary.is_object() ? summary.value("status", "") : "";
  const std::string dir = w.out_dir;
  if (auto wr = pipeline::writeFileAtomic(dir + "/manifest.json", manifest.dump(2) + "\n"); !wr) {
    failJob(w, "cannot write the manifest: " + wr.error().message);
    return;
  }
  // A copy of the config beside the results (fetch serves the result folder): the attempt's folder of
  // a Slurm job is below the job folder that holds it.
  if (dir != runDir(w.job_id)) {
    std::error_code ec;
    fs::copy_file(runDir(w.job_id) + "/config.json", dir + "/config.json", fs::copy_options::skip_existing,
                  ec);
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

void ServerImpl::failJob(Attempt& w, const std::string& reason) {
  w.finalized = true;
  book_.setQueued(w.job_id, false);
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

void ServerImpl::requeueJob(Attempt& w, const std::string& reason) {
  w.finalized = true;
  book_.setQueued(w.job_id, false);
  std::cerr << "runoutd: " << w.job_id << " attempt " << w.attempt << " lost: " << reason << std::endl;
  auto back = store_.requeueAttempt(w.job_id, reason);
  if (!back) {
    const std::string id = w.job_id;
    settleLater(
        id, [this, id, reason] { return store_.requeueAttempt(id, reason); }, reason, back.error());
    return;
  }
  book_.clearProgress(w.job_id);
  emitState(*back);
  schedule_needed_ = true;
}

void ServerImpl::cancelJob(Attempt& w) {
  w.finalized = true;
  book_.setQueued(w.job_id, false);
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

void ServerImpl::drainWorkerMessages() {
  for (;;) {
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(workers_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
    onWorkerMessage(parts);
  }
}

void ServerImpl::reap() {
  const std::vector<AttemptEnd> ended = backend_->poll();
  if (ended.empty()) return;
  // Messages a worker sent just before its end may still be queued: take them first.
  drainWorkerMessages();
  for (const AttemptEnd& end : ended) {
    auto it = attempts_.find(end.identity);
    if (it == attempts_.end()) continue;
    finishFromEnd(it->second, end);
    if (it->second.upload) it->second.upload->discard();  // a half upload of a lost or failed attempt
    attempts_.erase(it);
    schedule_needed_ = true;
  }
}

void ServerImpl::killOverdue() {
  const auto now = Clock::now();
  for (auto& [id, w] : attempts_) {
    if (w.wall_deadline && now >= *w.wall_deadline && !w.finalized) {
      std::ostringstream reason;
      reason << "the job ran longer than the wall-time limit of " << options_.max_job_wall_s
             << " s (--max-job-wall-s) and was stopped";
      if (w.upload) {
        reason << " by runoutd: its remote worker" << (w.worker_host.empty() ? "" : " " + w.worker_host)
               << " had not ended it " << kRemoteWallGraceS << " s after the limit";
      }
      w.limit_reason = reason.str();
      if (w.upload) {
        // `refused`, not only the backend's `cancel`: the attempt is given up here, so the worker must
        // drop it at once instead of resending a done that no attempt will take.
        ServerMessage stop;
        stop.kind = ServerMessage::Kind::kRefused;
        stop.job_id = w.job_id;
        stop.attempt = w.attempt;
        stop.message = w.limit_reason;
        sendToWorker(w.peer, encodeServerMessage(stop));
      }
      w.wall_deadline.reset();
      backend_->kill(id);
      continue;
    }
    if (w.kill_at && now >= *w.kill_at) {
      backend_->kill(id);
      w.kill_at.reset();
    }
  }
}

}  // namespace runout::runoutd
