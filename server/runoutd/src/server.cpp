#include "server/runoutd/server.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "server/pipeline/column_job.h"
#include "server/runoutd/handlers.h"
#include "server/runoutd/process.h"
#include "server/runoutd/worker_protocol.h"
#include "server/store/job_store.h"

namespace runout::runoutd {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// Signals reach the poll loop through a self-pipe: the handler writes the signal number, the loop
// polls the read end next to the sockets (no EINTR juggling, no timer).
int g_signal_pipe[2] = {-1, -1};

void onSignal(int sig) {
  const int saved = errno;
  const char byte = static_cast<char>(sig);
  [[maybe_unused]] const ssize_t n = ::write(g_signal_pipe[1], &byte, 1);
  errno = saved;
}

Result<bool> installSignalPipe() {
  if (g_signal_pipe[0] < 0) {
    if (::pipe2(g_signal_pipe, O_NONBLOCK | O_CLOEXEC) != 0) {
      return Error{ErrorCode::kIo, "cannot create the signal pipe", ""};
    }
  }
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGTERM, SIGINT, SIGCHLD}) ::sigaction(sig, &sa, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
  return true;
}

std::int64_t unixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string hostName() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

std::string sendable(zmq::message_t& m) { return std::string(static_cast<const char*>(m.data()), m.size()); }

}  // namespace

/// A worker process and the job attempt it runs.
struct Worker {
  std::string job_id;
  std::string user;
  std::int64_t attempt = 0;
  pid_t pid = -1;
  std::string identity;                     ///< its DEALER routing id
  std::int64_t started_ms = 0;              ///< [unix ms]
  bool finalized = false;                   ///< its job reached a terminal state already
  bool cancel_requested = false;
  std::optional<Clock::time_point> kill_at; ///< SIGKILL it then if still alive
  std::optional<Clock::time_point> last_event;  ///< last progress event sent to watchers
};

struct Watcher {
  std::string routing_id;
  bool delimiter = false;  ///< a REQ client: echo the empty frame
  std::string request_id;
};

class ServerImpl {
 public:
  ServerImpl(ServerOptions options, store::JobStore store)
      : options_(std::move(options)), store_(std::move(store)) {}

  Result<bool> start();
  int run();
  std::string endpoint_;

 private:
  void onClientMessage(std::vector<zmq::message_t>& parts);
  void onWorkerMessage(std::vector<zmq::message_t>& parts);
  void applyEffects(const Effects& effects);
  void schedule();
  void launch(const store::JobRecord& job);
  void reap();
  void killOverdue();
  void finishFromDone(Worker& w, const WorkerMessage& done);
  void finishFromExit(Worker& w, int wait_status);
  void complete(Worker& w, const nlohmann::json& summary);
  void failJob(Worker& w, const std::string& reason);
  void cancelJob(Worker& w);
  void emitState(const store::JobRecord& job);
  void emitEvent(const store::JobRecord& job, proto::EventKind kind);
  bool sendToClient(const std::string& routing_id, bool delimiter, const proto::Reply& reply);
  void shutdown();
  std::string runDir(const std::string& job_id) const { return (fs::path(options_.data_dir) / "runs" / job_id).string(); }

  ServerOptions options_;
  store::JobStore store_;
  JobBook book_;
  std::unique_ptr<RequestHandler> handler_;
  zmq::context_t ctx_{1};
  zmq::socket_t clients_{ctx_, zmq::socket_type::router};
  zmq::socket_t workers_{ctx_, zmq::socket_type::router};
  std::string worker_endpoint_;
  std::map<pid_t, Worker> workers_by_pid_;
  std::map<std::string, pid_t> pid_by_identity_;
  std::map<std::string, std::vector<Watcher>> watchers_;
  bool schedule_needed_ = true;
  std::string host_ = hostName();
};

Result<bool> ServerImpl::start() {
  HandlerConfig hc;
  hc.server_version = std::string("runoutd ") + RUNOUT_VERSION;
  hc.engine_version = std::string("runout-engine ") + RUNOUT_VERSION;
  hc.data_dir = options_.data_dir;
  hc.limits.max_message_bytes = options_.max_message_bytes;
  handler_ = std::make_unique<RequestHandler>(store_, book_, hc);
  if (options_.worker_exe.empty()) options_.worker_exe = selfDir() + "/runout-worker";

  try {
    clients_.set(zmq::sockopt::router_mandatory, 1);
    clients_.set(zmq::sockopt::linger, 0);
    // Far larger messages drop the connection instead of filling memory; up to the limit plus some
    // slack they arrive and get a limit_exceeded reply (PROTOCOL.md, "Transport").
    clients_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(options_.max_message_bytes + (64u << 10)));
    clients_.set(zmq::sockopt::sndhwm, 10000);
    clients_.bind(options_.bind);
    endpoint_ = clients_.get(zmq::sockopt::last_endpoint);
    workers_.set(zmq::sockopt::router_mandatory, 1);
    workers_.set(zmq::sockopt::linger, 0);
    workers_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(64u << 20));
    workers_.bind("tcp://127.0.0.1:0");
    worker_endpoint_ = workers_.get(zmq::sockopt::last_endpoint);
  } catch (const zmq::error_t& e) {
    return Error{ErrorCode::kInvalidArgument, "cannot bind " + options_.bind + ": " + e.what(), ""};
  }
  std::error_code ec;
  fs::create_directories(fs::path(options_.data_dir) / "runs", ec);
  if (ec) return Error{ErrorCode::kIo, "cannot create " + options_.data_dir + "/runs: " + ec.message(), ""};
  if (!options_.endpoint_file.empty()) {
    auto w = pipeline::writeFileAtomic(options_.endpoint_file, endpoint_ + "\n");
    if (!w) return w.error();
  }
  return installSignalPipe();
}

int ServerImpl::run() {
  // The endpoint goes to stdout first and alone, so a parent can read one line to learn it.
  std::cout << endpoint_ << std::endl;
  std::cerr << "runoutd: serving on " << endpoint_ << ", data in " << options_.data_dir << ", " << options_.jobs
            << " concurrent jobs" << std::endl;
  bool stop = false;
  while (!stop) {
    if (schedule_needed_) schedule();
    long timeout_ms = 500;
    for (const auto& [pid, w] : workers_by_pid_) {
      if (!w.kill_at) continue;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(*w.kill_at - Clock::now()).count();
      timeout_ms = std::max(0L, std::min<long>(timeout_ms, left + 1));
    }
    zmq::pollitem_t items[] = {{clients_.handle(), 0, ZMQ_POLLIN, 0},
                               {workers_.handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, g_signal_pipe[0], ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 3, std::chrono::milliseconds(timeout_ms));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
    }
    if (items[2].revents & ZMQ_POLLIN) {
      char buf[64];
      ssize_t n;
      while ((n = ::read(g_signal_pipe[0], buf, sizeof buf)) > 0) {
        for (ssize_t i = 0; i < n; ++i) {
          if (buf[i] == SIGTERM || buf[i] == SIGINT) stop = true;
        }
      }
    }
    if (stop) break;
    // Workers first: a done message that arrived with the exit is taken before the exit status.
    for (int budget = 0; budget < 1000; ++budget) {
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(workers_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
      onWorkerMessage(parts);
    }
    reap();
    killOverdue();
    for (int budget = 0; budget < 1000; ++budget) {
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(clients_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
      onClientMessage(parts);
    }
  }
  shutdown();
  return 0;
}

bool ServerImpl::sendToClient(const std::string& routing_id, bool delimiter, const proto::Reply& reply) {
  proto::Frames frames = proto::encodeReplyFrames(reply);
  try {
    if (!clients_.send(zmq::buffer(routing_id), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      return false;  // the client's pipe is full: drop (it re-asks with status)
    }
    if (delimiter) clients_.send(zmq::message_t(), zmq::send_flags::sndmore);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      clients_.send(zmq::buffer(frames[i]), i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    return true;
  } catch (const zmq::error_t&) {
    return false;  // EHOSTUNREACH: the client is gone
  }
}

void ServerImpl::onClientMessage(std::vector<zmq::message_t>& parts) {
  if (parts.empty()) return;
  const std::string routing_id = sendable(parts[0]);
  std::size_t first = 1;
  bool delimiter = false;
  if (parts.size() > 1 && parts[1].size() == 0) {
    delimiter = true;
    first = 2;
  }
  proto::Frames frames;
  for (std::size_t i = first; i < parts.size(); ++i) frames.push_back(sendable(parts[i]));
  HandlerOutcome out;
  try {
    out = handler_->handleFrames(frames);
  } catch (const std::exception& e) {
    // A handler bug must not take the server down: answer internal and go on.
    out = HandlerOutcome{proto::errorReply("", Error{ErrorCode::kInternal, std::string("internal error: ") + e.what(), ""}),
                         {}};
  }
  sendToClient(routing_id, delimiter, out.reply);
  if (out.effects.watch_job) {
    watchers_[*out.effects.watch_job].push_back({routing_id, delimiter, out.reply.request_id});
  }
  applyEffects(out.effects);
}

void ServerImpl::applyEffects(const Effects& effects) {
  for (const auto& job : effects.changed) emitEvent(job, proto::EventKind::kState);
  for (const auto& id : effects.stop_jobs) {
    for (auto& [pid, w] : workers_by_pid_) {
      if (w.job_id != id || w.finalized || w.cancel_requested) continue;
      w.cancel_requested = true;
      w.kill_at = Clock::now() + std::chrono::milliseconds(static_cast<long>(options_.cancel_grace_s * 1000));
      const std::string body = nlohmann::json{{"type", "cancel"}}.dump();
      try {
        if (workers_.send(zmq::buffer(w.identity), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
          workers_.send(zmq::buffer(kWorkerSignature), zmq::send_flags::sndmore);
          workers_.send(zmq::buffer(body), zmq::send_flags::none);
        }
      } catch (const zmq::error_t&) {
        // not connected yet: the kill deadline stops it
      }
    }
  }
  if (effects.schedule) schedule_needed_ = true;
}

void ServerImpl::emitEvent(const store::JobRecord& job, proto::EventKind kind) {
  auto it = watchers_.find(job.id);
  if (it == watchers_.end()) return;
  proto::ProgressEvent ev;
  ev.job_id = job.id;
  ev.seq = book_.seq(job);
  ev.at_ms = unixMs();
  ev.kind = kind;
  ev.state = proto::jobStateFromName(store::jobStateName(job.state)).value_or(proto::JobState::kFailed);
  ev.progress = book_.progress(job);
  ev.error = job.error;
  auto& list = it->second;
  for (std::size_t i = 0; i < list.size();) {
    if (sendToClient(list[i].routing_id, list[i].delimiter, proto::Reply{list[i].request_id, ev})) {
      ++i;
    } else if (kind == proto::EventKind::kProgress) {
      ++i;  // a full pipe drops a progress event; the client sees the seq gap
    } else {
      list.erase(list.begin() + static_cast<std::ptrdiff_t>(i));
    }
  }
  if (store::isTerminal(job.state) || list.empty()) watchers_.erase(it);
}

void ServerImpl::emitState(const store::JobRecord& job) {
  book_.bump(job);
  emitEvent(job, proto::EventKind::kState);
}

void ServerImpl::schedule() {
  schedule_needed_ = false;
  auto active = [&] {
    int n = 0;
    for (const auto& [pid, w] : workers_by_pid_) n += w.finalized ? 0 : 1;
    return n;
  };
  while (active() < options_.jobs) {
    auto claimed = store_.claimNext("local@" + host_);
    if (!claimed) {
      std::cerr << "runoutd: claim failed: " << claimed.error().describe() << std::endl;
      return;
    }
    if (!*claimed) return;
    launch(**claimed);
  }
}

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
    if (failed) emitState(*failed);
  };
  const std::string config_path = dir + "/config.json";
  if (auto wr = pipeline::writeFileAtomic(config_path, job.config_json + "\n"); !wr) {
    fail(wr.error().message);
    return;
  }
  std::ostringstream interval;
  interval << options_.progress_interval_s;
  auto pid = spawnProcess(options_.worker_exe,
                          {"--endpoint", worker_endpoint_, "--job-id", job.id, "--attempt",
                           std::to_string(job.attempts), "--config", config_path, "--out-dir", dir,
                           "--progress-interval-s", interval.str()},
                          dir + "/worker.log");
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
  const auto pid_it = pid_by_identity_.find(sendable(parts[0]));
  if (pid_it == pid_by_identity_.end()) return;  // an older attempt, or a stranger
  auto w_it = workers_by_pid_.find(pid_it->second);
  if (w_it == workers_by_pid_.end()) return;
  Worker& w = w_it->second;
  const auto msg = decodeWorkerMessage(sendable(parts[2]));
  if (!msg || msg->job_id != w.job_id || msg->attempt != w.attempt || w.finalized) return;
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
  failJob(w, describeExit(wait_status));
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
    manifest["seed"] = config.is_object() && config.contains("seed") ? config["seed"] : nlohmann::json(nullptr);
    manifest["created_at"] = proto::formatTimestamp(job->created_ms);
  }
  manifest["started_at"] = proto::formatTimestamp(w.started_ms);
  const std::int64_t finished = unixMs();
  manifest["finished_at"] = proto::formatTimestamp(finished);
  manifest["wall_s"] = static_cast<double>(finished - w.started_ms) / 1000.0;
  manifest["run_wall_s"] = summary.is_object() && summary.contains("wall_s") ? summary["wall_s"] : nlohmann::json(nullptr);
  manifest["run_status"] = summary.is_object() ? summary.value("status", "") : "";
  if (auto wr = pipeline::writeFileAtomic(dir + "/manifest.json", manifest.dump(2) + "\n"); !wr) {
    failJob(w, "cannot write the manifest: " + wr.error().message);
    return;
  }
  auto done = store_.markCompleted(w.job_id, summary.is_object() ? summary.dump() : "{}", dir);
  if (!done) {
    std::cerr << "runoutd: markCompleted " << w.job_id << ": " << done.error().describe() << std::endl;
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
    std::cerr << "runoutd: markFailed " << w.job_id << ": " << failed.error().describe() << std::endl;
    return;
  }
  emitState(*failed);
  schedule_needed_ = true;
}

void ServerImpl::cancelJob(Worker& w) {
  w.finalized = true;
  auto cancelled = store_.markCancelled(w.job_id);
  if (!cancelled) {
    std::cerr << "runoutd: markCancelled " << w.job_id << ": " << cancelled.error().describe() << std::endl;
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
    if (w.kill_at && now >= *w.kill_at) {
      ::kill(pid, SIGKILL);
      w.kill_at.reset();
    }
  }
}

void ServerImpl::shutdown() {
  // Stop taking requests first, then stop the workers, then requeue their jobs: the store's recovery
  // call turns every RUNNING job (all of them ours: the data-directory lock is held) into PENDING with
  // its attempts kept, or CANCELLED when its cancel was recorded, in one transaction. A kill -9 skips
  // this; the next start's recoverAfterRestart() does the same then. None lost, none doubled.
  clients_.close();
  for (auto& [pid, w] : workers_by_pid_) ::kill(pid, SIGKILL);
  for (auto& [pid, w] : workers_by_pid_) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  workers_by_pid_.clear();
  workers_.close();
  auto requeued = store_.recoverAfterRestart();
  if (!requeued) {
    std::cerr << "runoutd: requeue at shutdown failed (the next start retries): " << requeued.error().describe()
              << std::endl;
    return;
  }
  std::cerr << "runoutd: stopped; " << requeued->requeued.size() << " running job(s) requeued, "
            << requeued->failed.size() << " failed after too many attempts, " << requeued->cancelled.size()
            << " cancelled" << std::endl;
}

// ---------------------------------------------------------------------------------------------------

Result<std::unique_ptr<Server>> Server::create(const ServerOptions& options) {
  store::JobStoreOptions so;
  so.max_attempts = options.max_attempts;
  auto store = store::JobStore::open(options.data_dir, so);
  if (!store) return store.error();
  auto recovered = store->recoverAfterRestart();
  if (!recovered) return recovered.error();
  if (!recovered->requeued.empty() || !recovered->failed.empty() || !recovered->cancelled.empty()) {
    std::cerr << "runoutd: recovered after restart: " << recovered->requeued.size() << " requeued, "
              << recovered->failed.size() << " failed, " << recovered->cancelled.size() << " cancelled"
              << std::endl;
  }
  auto impl = std::make_unique<ServerImpl>(options, std::move(*store));
  if (auto started = impl->start(); !started) return started.error();
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

Server::Server(std::unique_ptr<ServerImpl> impl) : impl_(std::move(impl)) {}
Server::~Server() = default;
std::string Server::endpoint() const { return impl_->endpoint_; }
int Server::run() { return impl_->run(); }

}  // namespace runout::runoutd
