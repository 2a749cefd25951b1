#include "server/runoutd/server.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <zmq_addon.hpp>

#include "pipeline/column_job.h"
#include "server/runoutd/process.h"
#include "server_impl.h"

namespace runout::runoutd {

namespace fs = std::filesystem;

namespace {

// SIGTERM, SIGINT and SIGCHLD are blocked in every thread (blockServerSignals runs before the ZeroMQ
// context starts its I/O threads, which inherit the mask) and read from a signalfd that the poll loop
// watches beside the sockets. A signal handler instead would make any libzmq call fail with EINTR when a
// worker exits at the wrong moment (zmq_msg_recv documents EINTR even with ZMQ_DONTWAIT), and the
// resulting zmq::error_t would end the server.
int g_signal_fd = -1;

sigset_t serverSignals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGCHLD);
  sigaddset(&set, SIGHUP);  // reload the users file
  return set;
}

}  // namespace

Result<bool> blockServerSignals() {
  const sigset_t set = serverSignals();
  if (::pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0)
    return Error{ErrorCode::kInternal, "cannot block signals", ""};
  if (g_signal_fd < 0) g_signal_fd = ::signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
  if (g_signal_fd < 0)
    return Error{ErrorCode::kIo, std::string("signalfd failed: ") + std::strerror(errno), ""};
  ::signal(SIGPIPE, SIG_IGN);
  return true;
}

Result<bool> ServerImpl::start() {
  HandlerConfig hc;
  hc.server_version = std::string("runoutd ") + RUNOUT_VERSION;
  hc.engine_version = std::string("runout-engine ") + RUNOUT_VERSION;
  hc.data_dir = options_.data_dir;
  hc.limits.max_message_bytes = options_.max_message_bytes;
  hc.quotas.queued_jobs = options_.quota_queued_jobs;
  hc.quotas.running_jobs = options_.quota_running_jobs;
  hc.quotas.core_hours = options_.quota_core_hours;
  hc.quotas.cores_per_job = options_.cores_per_job;
  hc.quotas.admins = {options_.admins.begin(), options_.admins.end()};
  // The users file's admins are exempt too; zap_ is made below (setUpClientAuth) and read at each call.
  hc.quotas.is_admin_role = [this](const std::string& user) {
    return zap_ != nullptr && zap_->roleOf(user) == Role::kAdmin;
  };
  handler_ = std::make_unique<RequestHandler>(store_, book_, hc);
  scheduler_ = std::make_unique<Scheduler>(store_, handler_->config().quotas);
  if (options_.worker_exe.empty()) options_.worker_exe = selfDir() + "/runout-worker";

  try {
    clients_.set(zmq::sockopt::router_mandatory, 1);
    clients_.set(zmq::sockopt::linger, 0);
    // Far larger messages drop the connection instead of filling memory; up to the limit plus some
    // slack they arrive and get a limit_exceeded reply (PROTOCOL.md, "Transport").
    clients_.set(zmq::sockopt::maxmsgsize, static_cast<int64_t>(options_.max_message_bytes + (64u << 10)));
    // Per peer: at most this many replies and events queued (the OutboundLedger bounds their bytes).
    clients_.set(zmq::sockopt::sndhwm, options_.client_sndhwm);
    // ZMTP heartbeats: a peer that stops answering for 30 s has its connection closed by libzmq, so
    // its watches end at the next event (EHOSTUNREACH) instead of lingering.
    clients_.set(zmq::sockopt::heartbeat_ivl, 10000);
    clients_.set(zmq::sockopt::heartbeat_timeout, 30000);
    if (auto auth = setUpClientAuth(); !auth) return auth.error();
    clients_.bind(options_.bind);
    endpoint_ = clients_.get(zmq::sockopt::last_endpoint);
    workers_.set(zmq::sockopt::router_mandatory, 1);
    workers_.set(zmq::sockopt::linger, 0);
    // A remote worker's largest message is one upload chunk and its header.
    workers_.set(zmq::sockopt::maxmsgsize,
                 backend_->uploads() ? static_cast<int64_t>(options_.remote.max_chunk_bytes + (64u << 10))
                                     : static_cast<int64_t>(64u << 20));
    if (backend_->uploads()) {
      // Dead remote-worker connections are closed by ZMTP heartbeats (a worker that reconnects gets a
      // new routing id and proves its session again).
      workers_.set(zmq::sockopt::heartbeat_ivl, 5000);
      workers_.set(zmq::sockopt::heartbeat_timeout, 15000);
    }
  } catch (const zmq::error_t& e) {
    return Error{ErrorCode::kInvalidArgument, "cannot bind " + options_.bind + ": " + e.what(), ""};
  }
  try {
    // Workers of every backend connect here; each message is checked against its attempt's token.
    workers_.bind(options_.worker_bind);
    worker_endpoint_ = options_.worker_endpoint.empty() ? workers_.get(zmq::sockopt::last_endpoint)
                                                        : options_.worker_endpoint;
  } catch (const zmq::error_t& e) {
    return Error{ErrorCode::kInvalidArgument,
                 "cannot bind the worker channel " + options_.worker_bind + ": " + e.what(), ""};
  }
  backend_->attachChannel([this](const std::string& peer, const std::string& json_frame) {
    return sendToWorker(peer, json_frame);
  });
  std::error_code ec;
  fs::create_directories(fs::path(options_.data_dir) / "runs", ec);
  if (ec) return Error{ErrorCode::kIo, "cannot create " + options_.data_dir + "/runs: " + ec.message(), ""};
  if (!options_.endpoint_file.empty()) {
    auto w = pipeline::writeFileAtomic(options_.endpoint_file, endpoint_ + "\n");
    if (!w) return w.error();
  }
  return true;
}

int ServerImpl::run() {
  // The endpoint goes to stdout first and alone, so a parent can read one line to learn it.
  std::cout << endpoint_ << std::endl;
  std::cerr << "runoutd: serving on " << endpoint_ << ", data in " << options_.data_dir << ", backend "
            << backend_->name() << ": " << backend_->capacity() << ", workers connect to " << worker_endpoint_
            << std::endl;
  bool stop = false;
  while (!stop) {
    if (Clock::now() >= next_periodic_) {
      // Once a second: retry job ends the store could not record, and look at the queue even when no
      // request came (a claim that failed on a full disk must resume by itself when space returns).
      next_periodic_ = Clock::now() + std::chrono::seconds(1);
      retrySettlements();
      ensureReserve();
      schedule_needed_ = true;
    }
    if (schedule_needed_) schedule();
    long timeout_ms = 500;
    for (const auto& [id, w] : attempts_) {
      for (const auto& at : {w.kill_at, w.wall_deadline}) {
        if (!at) continue;
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(*at - Clock::now()).count();
        timeout_ms = std::max(0L, std::min<long>(timeout_ms, left + 1));
      }
    }
    zmq::pollitem_t items[] = {{clients_.handle(), 0, ZMQ_POLLIN, 0},
                               {workers_.handle(), 0, ZMQ_POLLIN, 0},
                               {nullptr, g_signal_fd, ZMQ_POLLIN, 0}};
    try {
      zmq::poll(items, 3, std::chrono::milliseconds(timeout_ms));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
    }
    if (items[2].revents & ZMQ_POLLIN) {
      signalfd_siginfo info{};
      while (::read(g_signal_fd, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
        if (info.ssi_signo == SIGTERM || info.ssi_signo == SIGINT) stop = true;
        if (info.ssi_signo == SIGHUP && zap_) zap_->requestReload();
        // SIGCHLD needs nothing here: reap() below runs every turn.
      }
    }
    if (stop) break;
    try {
      // Workers first: a done message that arrived with the exit is taken before the exit status.
      for (int budget = 0; budget < 1000; ++budget) {
        std::vector<zmq::message_t> parts;
        if (!zmq::recv_multipart(workers_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
        onWorkerMessage(parts);
      }
      reap();
      killOverdue();
      for (int budget = 0; budget < 1000; ++budget) {
        auto in = recvBounded(clients_, options_.max_message_bytes);
        if (!in) break;
        onClientMessage(*in);
      }
      expireIdlePeers();
    } catch (const zmq::error_t& e) {
      // Not expected (signals are blocked, sends are DONTWAIT); one bad turn must not end the server.
      std::cerr << "runoutd: ZeroMQ error in the poll loop (going on): " << e.what() << std::endl;
    }
  }
  shutdown();
  return 0;
}

SendResult ServerImpl::sendToClient(const std::string& routing_id, bool delimiter,
                                    const proto::Reply& reply) {
  proto::Frames frames = proto::encodeReplyFrames(reply);
  std::size_t bytes = 0;
  for (const auto& f : frames) bytes += f.size();
  // Reply credit (outbound.h): what this peer has not read yet, and all peers together, stay bounded.
  if (!outbound_.admits(routing_id, bytes)) return SendResult::kFull;
  try {
    if (!clients_.send(zmq::buffer(routing_id), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) {
      return SendResult::kFull;  // the client's pipe is full: drop (it re-asks with status)
    }
    if (delimiter) clients_.send(zmq::message_t(), zmq::send_flags::sndmore);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      clients_.send(outbound_.frame(routing_id, std::move(frames[i])),
                    i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
    return SendResult::kSent;
  } catch (const zmq::error_t&) {
    return SendResult::kGone;  // EHOSTUNREACH: the client is gone
  }
}

bool ServerImpl::sendToWorker(const std::string& peer, const std::string& json_frame) {
  try {
    if (!workers_.send(zmq::buffer(peer), zmq::send_flags::sndmore | zmq::send_flags::dontwait)) return false;
    workers_.send(zmq::buffer(kWorkerSignature), zmq::send_flags::sndmore);
    workers_.send(zmq::buffer(json_frame), zmq::send_flags::none);
    return true;
  } catch (const zmq::error_t&) {
    return false;  // EHOSTUNREACH: that connection is gone (a remote worker resends on its new one)
  }
}

void ServerImpl::forgetPeer(const std::string& routing_id) {
  watchers_.removePeer(routing_id);
  peers_.remove(routing_id);
  outbound_.forget(routing_id);
}

void ServerImpl::expireIdlePeers() {
  const auto now = Clock::now();
  if (now < next_expiry_) return;
  next_expiry_ = now + std::chrono::seconds(1);
  const auto gone = peers_.expire(now, [&](const std::string& id) { return watchers_.hasPeer(id); });
  for (const auto& id : gone) outbound_.forget(id);
}

void ServerImpl::onClientMessage(InboundMessage& in) {
  auto& parts = in.parts;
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
  auto peekId = [&]() -> std::string {
    if (frames.size() < 2) return "";
    return proto::peekRequestId(nlohmann::json::parse(frames[1], nullptr, false));
  };
  if (!peers_.touch(routing_id, Clock::now())) {
    sendToClient(routing_id, delimiter,
                 proto::errorReply(peekId(), Error{ErrorCode::kUnavailable,
                                                   "the server serves " + std::to_string(peers_.capacity()) +
                                                       " connections already (--max-clients); retry later",
                                                   ""}));
    outbound_.forget(routing_id);
    return;
  }
  if (in.over_limit) {
    sendToClient(routing_id, delimiter,
                 proto::errorReply(peekId(),
                                   Error{ErrorCode::kLimitExceeded,
                                         "message of " + std::to_string(in.frames) + " frames and " +
                                             std::to_string(in.total_bytes) + " bytes is over the limit of " +
                                             std::to_string(options_.max_message_bytes) +
                                             " bytes, all frames (--max-message-bytes)",
                                         ""}));
    return;
  }
  HandlerOutcome out;
  try {
    out = handleClient(parts.back(), frames, outbound_.room(routing_id));
  } catch (const std::exception& e) {
    // A handler bug must not take the server down: answer internal and go on.
    out = HandlerOutcome{
        proto::errorReply("", Error{ErrorCode::kInternal, std::string("internal error: ") + e.what(), ""}),
        {}};
  }
  if (out.effects.watch_job) {
    // Registered before the reply is sent, so a refused watch is answered with the limit instead.
    auto added = watchers_.add(
        Watcher{routing_id, delimiter, out.reply.request_id, *out.effects.watch_job, out.effects.watch_user});
    if (!added) {
      out.reply = proto::errorReply(out.reply.request_id, added.error());
      out.effects.watch_job.reset();
    }
  }
  if (sendToClient(routing_id, delimiter, out.reply) == SendResult::kGone) forgetPeer(routing_id);
  applyEffects(out.effects);
}

void ServerImpl::applyEffects(const Effects& effects) {
  for (const auto& job : effects.changed) emitEvent(job, proto::EventKind::kState);
  for (const auto& id : effects.stop_jobs) {
    for (auto& [identity, w] : attempts_) {
      if (w.job_id != id || w.finalized || w.cancel_requested) continue;
      w.cancel_requested = true;
      w.kill_at = Clock::now() + std::chrono::milliseconds(static_cast<long>(options_.cancel_grace_s * 1000));
      // A remote worker holds several attempts on one connection: its cancel names the attempt.
      ServerMessage cancel;
      cancel.kind = ServerMessage::Kind::kCancel;
      cancel.job_id = w.job_id;
      cancel.attempt = w.attempt;
      const std::string body =
          backend_->uploads() ? encodeServerMessage(cancel) : encodeWorkerCommand(WorkerCommand::kCancel);
      const std::string peer = backend_->channelPeer(identity).value_or(w.peer);
      // Not connected yet: the kill deadline stops it.
      if (!peer.empty()) sendToWorker(peer, body);
      backend_->cancel(identity, !w.peer.empty());
    }
  }
  if (effects.schedule) schedule_needed_ = true;
}

void ServerImpl::emitEvent(const store::JobRecord& job, proto::EventKind kind) {
  const std::vector<std::uint64_t> ids = watchers_.ofJob(job.id);
  if (ids.empty()) return;
  proto::ProgressEvent ev;
  ev.job_id = job.id;
  ev.seq = book_.seq(job);
  ev.at_ms = unixMs();
  ev.kind = kind;
  ev.state =
      job.state == store::JobState::kRunning && book_.queued(job.id) ? store::JobState::kPending : job.state;
  ev.progress = book_.progress(job);
  ev.error = job.error;
  for (std::uint64_t id : ids) {
    const Watcher* w = watchers_.find(id);
    if (w == nullptr) continue;  // removed with its peer while this loop ran
    const SendResult sent = sendToClient(w->routing_id, w->delimiter, proto::Reply{w->request_id, ev});
    if (sent == SendResult::kGone) {
      const std::string peer = w->routing_id;  // a copy: forgetPeer removes *w
      forgetPeer(peer);                        // O(its watches), each removal O(1)
    } else if (sent == SendResult::kFull && kind == proto::EventKind::kState) {
      watchers_.remove(id);  // a lost state change cannot be made good by later events: end the watch
    }
    // A full pipe drops a progress event; the client sees the seq gap.
  }
  if (store::isTerminal(job.state)) watchers_.removeJob(job.id);
}

void ServerImpl::emitState(const store::JobRecord& job) {
  book_.bump(job);
  emitEvent(job, proto::EventKind::kState);
}

void ServerImpl::shutdown() {
  // Stop taking requests first, then stop the workers, then requeue their jobs: the store's recovery
  // call turns every RUNNING job (all of them ours: the data-directory lock is held) into PENDING with
  // its attempts kept, or CANCELLED when its cancel was recorded, in one transaction. A kill -9 skips
  // this; the next start's recoverAfterRestart() does the same then. None lost, none doubled.
  clients_.close();
  backend_->shutdown();
  attempts_.clear();
  workers_.close();
  auto requeued = store_.recoverAfterRestart();
  if (!requeued) {
    std::cerr << "runoutd: requeue at shutdown failed (the next start retries): "
              << requeued.error().describe() << std::endl;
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
  if (auto prepared = prepareDataDir(options); !prepared) return prepared.error();
  auto store = store::JobStore::open(options.data_dir, so);
  if (!store) return store.error();
  auto recovered = store->recoverAfterRestart();
  if (!recovered) return recovered.error();
  if (!recovered->requeued.empty() || !recovered->failed.empty() || !recovered->cancelled.empty()) {
    std::cerr << "runoutd: recovered after restart: " << recovered->requeued.size() << " requeued, "
              << recovered->failed.size() << " failed, " << recovered->cancelled.size() << " cancelled"
              << std::endl;
  }
  // Before the ZeroMQ context (a member of ServerImpl) starts threads: they inherit the signal mask.
  if (auto blocked = blockServerSignals(); !blocked) return blocked.error();
  auto backend = makeBackend(options);
  if (!backend) return backend.error();
  auto impl = std::make_unique<ServerImpl>(options, std::move(*store), std::move(*backend));
  if (auto started = impl->start(); !started) return started.error();
  return std::unique_ptr<Server>(new Server(std::move(impl)));
}

Server::Server(std::unique_ptr<ServerImpl> impl) : impl_(std::move(impl)) {}
Server::~Server() = default;
std::string Server::endpoint() const { return impl_->endpoint_; }
int Server::run() { return impl_->run(); }

}  // namespace runout::runoutd
