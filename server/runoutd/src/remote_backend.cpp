#include "remote_backend.h"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <sstream>

#include "server/runoutd/worker_auth.h"
#include "server/runoutd/worker_protocol.h"

namespace runout::runoutd {

namespace {
constexpr std::size_t kMaxWorkers = 1024;  ///< sessions held at once
}  // namespace

int RemoteBackend::slots() const {
  int cores = 0;
  for (const auto& [id, w] : workers_) cores += w.cores;
  return cores;
}

std::string RemoteBackend::capacity() const {
  return "jobs run on connected remote workers; " + std::to_string(workers_.size()) + " connected (" +
         std::to_string(slots()) + " cores)";
}

Result<std::string> RemoteBackend::launch(const LaunchSpec& spec) {
  std::ifstream in(spec.config_path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) return Error{ErrorCode::kIo, "cannot read " + spec.config_path, ""};
  Held h;
  h.spec = spec;
  h.config = text.str();
  held_[spec.identity] = std::move(h);
  queue_.push_back(spec.identity);
  return std::string("remote");
}

void RemoteBackend::sendCancel(const Held& held) {
  const auto w = workers_.find(held.worker);
  if (w == workers_.end() || !send_) return;
  ServerMessage m;
  m.kind = ServerMessage::Kind::kCancel;
  m.job_id = held.spec.job_id;
  m.attempt = held.spec.attempt;
  send_(w->second.peer, encodeServerMessage(m));
}

void RemoteBackend::release(const std::string& identity) {
  const auto it = held_.find(identity);
  if (it == held_.end()) return;
  if (const auto w = workers_.find(it->second.worker); w != workers_.end()) {
    w->second.used -= it->second.threads;
    w->second.attempts.erase(identity);
  }
  queue_.erase(std::remove(queue_.begin(), queue_.end(), identity), queue_.end());
  held_.erase(it);
}

void RemoteBackend::cancel(const std::string& identity, bool) {
  const auto it = held_.find(identity);
  if (it == held_.end() || !it->second.worker.empty()) return;  // taken: the cancel went to its worker
  release(identity);
  ended_.push_back(
      AttemptEnd{identity, AttemptEnd::How::kExited, false, "cancelled before a worker took it", 0});
}

void RemoteBackend::kill(const std::string& identity) {
  const auto it = held_.find(identity);
  if (it == held_.end()) return;
  sendCancel(it->second);
  release(identity);
  ended_.push_back(AttemptEnd{identity, AttemptEnd::How::kExited, false, "stopped by runoutd", 0});
}

void RemoteBackend::finished(const std::string& identity) {
  if (held_.count(identity) == 0) return;
  release(identity);
  ended_.push_back(AttemptEnd{identity, AttemptEnd::How::kExited, true, "its remote worker finished it", 0});
}

void RemoteBackend::assign(Held& held, Worker& worker) {
  const int asked = held.spec.threads;  // the config's threads; 0: every core of the worker
  held.threads = asked <= 0 ? worker.cores : std::min(asked, worker.cores);
  held.worker = worker.session;
  held.assigned_at = Clock::now();
  held.seen = false;
  worker.used += held.threads;
  worker.attempts.insert(held.spec.identity);
  ServerMessage m;
  m.kind = ServerMessage::Kind::kAssign;
  m.job_id = held.spec.job_id;
  m.attempt = held.spec.attempt;
  m.token = held.spec.secret;
  m.config = held.config;
  m.threads = held.threads;
  m.progress_interval_s = progress_interval_s_;
  m.max_files = options_.max_files;
  m.max_output_bytes = options_.max_job_output_bytes;
  m.max_wall_s = held.spec.max_time_limit_s;  // --max-job-wall-s, as for a local worker
  if (send_) send_(worker.peer, encodeServerMessage(m));
}

void RemoteBackend::loseWorker(Worker& worker, const std::string& reason) {
  std::cerr << "runoutd: remote worker " << worker.name << " (" << worker.session << ") lost: " << reason
            << "; " << worker.attempts.size() << " attempt(s) requeued" << std::endl;
  const std::set<std::string> attempts = worker.attempts;
  for (const auto& identity : attempts) {
    release(identity);
    ended_.push_back(AttemptEnd{identity, AttemptEnd::How::kLost, false,
                                "remote worker " + worker.name + " " + reason, 0});
  }
  session_by_peer_.erase(worker.peer);
  workers_.erase(worker.session);  // `worker` dangles from here on
}

std::vector<AttemptEnd> RemoteBackend::poll() {
  const auto now = Clock::now();
  const auto timeout = std::chrono::duration<double>(options_.heartbeat_timeout_s);
  std::vector<std::string> silent;
  for (auto& [id, w] : workers_) {
    if (now - w.last_heard > timeout) silent.push_back(id);
  }
  for (const auto& id : silent) {
    std::ostringstream why;
    why << "was silent for more than " << options_.heartbeat_timeout_s << " s (remote.heartbeat_timeout_s)";
    loseWorker(workers_.at(id), why.str());
  }
  // Oldest first, each to the worker with the most free cores that fits it (spreads a sweep).
  for (auto it = queue_.begin(); it != queue_.end();) {
    Held& h = held_.at(*it);
    Worker* best = nullptr;
    for (auto& [id, w] : workers_) {
      if (now < w.paused_until) continue;
      const int need = h.spec.threads <= 0 ? w.cores : std::min(h.spec.threads, w.cores);
      if (w.cores - w.used >= need && (best == nullptr || w.cores - w.used > best->cores - best->used))
        best = &w;
    }
    if (best == nullptr) {
      ++it;
      continue;
    }
    assign(h, *best);
    it = queue_.erase(it);
  }
  std::vector<AttemptEnd> out;
  out.swap(ended_);
  return out;
}

void RemoteBackend::shutdown() {
  for (const auto& [identity, h] : held_) sendCancel(h);
  held_.clear();
  queue_.clear();
  workers_.clear();
  session_by_peer_.clear();
}

RemoteBackend::Worker* RemoteBackend::byPeer(const std::string& peer) {
  const auto s = session_by_peer_.find(peer);
  if (s == session_by_peer_.end()) return nullptr;
  const auto w = workers_.find(s->second);
  return w == workers_.end() ? nullptr : &w->second;
}

void RemoteBackend::heardFrom(const std::string& peer) {
  if (Worker* w = byPeer(peer)) w->last_heard = Clock::now();
}

std::optional<std::string> RemoteBackend::channelPeer(const std::string& identity) const {
  const auto h = held_.find(identity);
  if (h == held_.end()) return std::string();  // not held (any more): no connection may speak for it
  const auto w = workers_.find(h->second.worker);
  if (w == workers_.end()) return std::string();
  return w->second.peer;
}

void RemoteBackend::onControl(const std::string& peer, const RemoteControl& msg) {
  if (!send_) return;
  auto it = workers_.find(msg.session);
  const bool known = it != workers_.end() && !msg.session_secret.empty() &&
                     secretsEqual(msg.session_secret, it->second.secret);
  if (msg.kind == RemoteControl::Kind::kHello) {
    ServerMessage welcome;
    welcome.kind = ServerMessage::Kind::kWelcome;
    welcome.heartbeat_s = std::max(0.2, options_.heartbeat_timeout_s / 4);
    welcome.max_chunk_bytes = options_.max_chunk_bytes;
    if (known) {
      Worker& w = it->second;
      session_by_peer_.erase(w.peer);
      w.peer = peer;
      session_by_peer_[peer] = w.session;
      w.last_heard = Clock::now();
      welcome.resumed = true;
      welcome.session = w.session;
      welcome.session_secret = w.secret;
      std::cerr << "runoutd: remote worker " << w.name << " (" << w.session << ") reconnected" << std::endl;
    } else {
      // Bounded: a process holding an allowed key cannot make the server keep sessions (or claim jobs
      // for cores) without end; a silent session goes after the heartbeat timeout.
      if (workers_.size() >= kMaxWorkers) {
        std::cerr << "runoutd: remote worker " << msg.name.substr(0, 64) << " not taken: " << kMaxWorkers
                  << " workers are joined already" << std::endl;
        return;
      }
      auto secret = newWorkerSecret();
      if (!secret) return;
      Worker w;
      std::ostringstream session;  // (not "w" + to_string: GCC 12 warns falsely, -Werror=restrict)
      session << 'w' << next_session_++;
      w.session = session.str();
      w.secret = *secret;
      w.peer = peer;
      w.name = msg.name.empty() ? w.session : msg.name;
      w.cores = msg.cores;
      w.last_heard = Clock::now();
      welcome.session = w.session;
      welcome.session_secret = w.secret;
      session_by_peer_[peer] = w.session;
      std::cerr << "runoutd: remote worker " << w.name << " joined as " << w.session << " with " << w.cores
                << " core(s)" << std::endl;
      workers_[w.session] = std::move(w);
    }
    send_(peer, encodeServerMessage(welcome));
    return;
  }
  if (!known) {
    // A session the server no longer knows (lost after a silence, or from before a restart): say so,
    // the worker drops its attempts (their jobs were requeued) and says hello again.
    if (!msg.running.empty()) {
      std::string names;
      for (const auto& id : msg.running) names += (names.empty() ? "" : ", ") + id.substr(0, 64);
      std::cerr << "runoutd: dropped a late message of remote-worker session " << msg.session.substr(0, 16)
                << ", which the server gave up, naming " << msg.running.size() << " attempt(s) (" << names
                << "); told to join again" << std::endl;
    }
    ServerMessage welcome;
    welcome.kind = ServerMessage::Kind::kWelcome;
    welcome.resumed = false;
    send_(peer, encodeServerMessage(welcome));
    return;
  }
  Worker& w = it->second;
  if (w.peer != peer) {  // the same worker on a new connection (it reconnected)
    std::cerr << "runoutd: remote worker " << w.name << " (" << w.session << ") is on a new connection"
              << std::endl;
    session_by_peer_.erase(w.peer);
    w.peer = peer;
    session_by_peer_[peer] = w.session;
  }
  w.last_heard = Clock::now();
  switch (msg.kind) {
    case RemoteControl::Kind::kHello:
      break;
    case RemoteControl::Kind::kHeartbeat: {
      const std::set<std::string> listed(msg.running.begin(), msg.running.end());
      const std::set<std::string> mine = w.attempts;
      const auto resend_after =
          std::chrono::duration<double>(std::max(0.4, options_.heartbeat_timeout_s / 2));
      for (const auto& identity : mine) {
        Held& h = held_.at(identity);
        if (listed.count(identity) != 0) {
          h.seen = true;
        } else if (h.seen) {
          // It had the attempt and dropped it without a done: lost (it restarted, or the run died).
          const std::string name = w.name;
          release(identity);
          ended_.push_back(AttemptEnd{identity, AttemptEnd::How::kLost, false,
                                      "remote worker " + name + " no longer holds the attempt", 0});
        } else if (Clock::now() - h.assigned_at > resend_after) {
          // The assign never arrived (a reconnect in between): send it again; the worker ignores a
          // duplicate of an attempt it already holds.
          w.used -= h.threads;
          w.attempts.erase(identity);
          assign(h, w);
        }
      }
      break;
    }
    case RemoteControl::Kind::kBye:
      loseWorker(w, "left (bye)");
      break;
    case RemoteControl::Kind::kReject: {
      const std::string identity = workerIdentity(msg.job_id, msg.attempt);
      const auto h = held_.find(identity);
      if (h == held_.end() || h->second.worker != w.session) break;
      std::cerr << "runoutd: remote worker " << w.name << " rejected " << identity << ": " << msg.message
                << std::endl;
      w.used -= h->second.threads;
      w.attempts.erase(identity);
      h->second.worker.clear();
      queue_.push_front(identity);
      w.paused_until = Clock::now() + std::chrono::seconds(1);
      break;
    }
  }
}

}  // namespace runout::runoutd
