// Test helpers for the runoutd tests: a real runoutd process on tcp://127.0.0.1 port 0 (the endpoint is
// read from its first stdout line: no fixed port, no sleep) in a temporary data directory, and a small
// DEALER client that sends requests, matches replies by request_id and queues watch events.
#pragma once

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "proto/envelope.h"

namespace runout::testing {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

/// The whole content of a file ("" when it cannot be read).
inline std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// prefix followed by the decimal i ("k" + "7"). Built with append: GCC 12's -Wrestrict misfires on
/// `"literal" + std::to_string(i)` at -O3.
inline std::string numbered(const char* prefix, long long i) {
  std::string s(prefix);
  s.append(std::to_string(i));
  return s;
}

/// A fresh folder under /tmp, removed by the destructor.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/runoutd-test-XXXXXX";
    const char* p = ::mkdtemp(tmpl);
    if (p == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = p;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// runoutd run until it exits by itself (a start that must be refused): exit status and stderr; -1 and a
/// message when it has not exited within 20 s (then it is killed).
inline std::pair<int, std::string> runToExit(std::vector<std::string> args) {
  TempDir logs;
  const std::string err_path = logs.path() + "/stderr";
  args.insert(args.begin(), RUNOUTD_PATH);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    ::dup2(err, 2);
    ::dup2(null_fd, 1);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  const auto deadline = Clock::now() + 20s;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (Clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return {-1, "runoutd did not exit: " + readFile(err_path)};
    }
    std::this_thread::sleep_for(20ms);
  }
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, readFile(err_path)};
}

/// One runoutd process.
class ServerProcess {
 public:
  /// stderr_path: when set, runoutd's stderr (its log) is appended to that file instead of the test's.
  ServerProcess(std::string data_dir, std::vector<std::string> extra_args = {}, std::string stderr_path = {})
      : data_dir_(std::move(data_dir)), extra_(std::move(extra_args)), stderr_path_(std::move(stderr_path)) {
    start();
  }
  ~ServerProcess() { terminate(); }

  void start() {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
    std::vector<std::string> args = {RUNOUTD_PATH, "--bind",          "tcp://127.0.0.1:0",    "--data-dir",
                                     data_dir_,    "--endpoint-file", data_dir_ + "/endpoint"};
    args.insert(args.end(), extra_.begin(), extra_.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ == 0) {
      if (!stderr_path_.empty()) {
        const int err = ::open(stderr_path_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0600);
        if (err >= 0) ::dup2(err, 2);
      }
      ::dup2(fds[1], 1);
      ::close(fds[0]);
      ::close(fds[1]);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    endpoint_.clear();
    char c;
    while (::read(fds[0], &c, 1) == 1 && c != '\n') endpoint_ += c;
    ::close(fds[0]);  // runoutd prints nothing more on stdout
    if (endpoint_.empty()) throw std::runtime_error("runoutd did not start");
  }

  /// SIGKILL, then reap.
  void kill9() { stop(SIGKILL); }
  /// SIGTERM (clean shutdown), then reap; returns the wait status.
  int terminate() { return stop(SIGTERM); }

  pid_t pid() const { return pid_; }
  const std::string& endpoint() const { return endpoint_; }
  const std::string& dataDir() const { return data_dir_; }

  /// Pids of the runout-worker processes this server runs now.
  std::vector<pid_t> workerPids() const {
    std::vector<pid_t> out;
    DIR* d = ::opendir("/proc");
    if (d == nullptr) return out;
    while (dirent* e = ::readdir(d)) {
      const pid_t p = static_cast<pid_t>(std::atoi(e->d_name));
      if (p <= 0) continue;
      std::ifstream stat("/proc/" + std::string(e->d_name) + "/stat");
      std::string line;
      std::getline(stat, line);
      const auto close = line.rfind(')');
      if (close == std::string::npos || line.find("(runout-worker)") == std::string::npos) continue;
      char state = 0;
      int ppid = 0;
      if (std::sscanf(line.c_str() + close + 1, " %c %d", &state, &ppid) == 2 && ppid == pid_ &&
          state != 'Z') {
        out.push_back(p);
      }
    }
    ::closedir(d);
    return out;
  }

 private:
  int stop(int sig) {
    if (pid_ <= 0) return 0;
    ::kill(pid_, sig);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

  std::string data_dir_;
  std::vector<std::string> extra_;
  std::string stderr_path_;
  pid_t pid_ = -1;
  std::string endpoint_;
};

/// CURVE keys of a test client (Z85): the server's public key and the client's keypair.
struct ClientCurve {
  std::string server_public, public_key, secret_key;
};

/// A DEALER client speaking the protocol.
class TestClient {
 public:
  TestClient(zmq::context_t& ctx, const std::string& endpoint, std::string user = "alice",
             const ClientCurve* curve = nullptr)
      : socket_(ctx, zmq::socket_type::dealer), user_(std::move(user)) {
    socket_.set(zmq::sockopt::linger, 0);
    if (curve != nullptr) {
      socket_.set(zmq::sockopt::curve_serverkey, curve->server_public);
      socket_.set(zmq::sockopt::curve_publickey, curve->public_key);
      socket_.set(zmq::sockopt::curve_secretkey, curve->secret_key);
    }
    socket_.connect(endpoint);
  }

  /// Sends raw frames (no routing id: the DEALER adds none).
  void sendFrames(const std::vector<std::string>& frames) {
    for (std::size_t i = 0; i < frames.size(); ++i) {
      socket_.send(zmq::buffer(frames[i]),
                   i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
    }
  }

  /// Receives the next message that is not an event (events are queued); nullopt on timeout.
  std::optional<std::vector<std::string>> recvReplyFrames(std::chrono::milliseconds timeout = 10s) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      auto frames = recvRaw(deadline);
      if (!frames) return std::nullopt;
      json body = frames->size() > 1 ? json::parse((*frames)[1], nullptr, false) : json();
      if (body.is_object() && body.value("type", "") == "event") {
        events_.push_back(body);
        continue;
      }
      return frames;
    }
  }

  /// One request: fills request_id and user when absent; returns the reply with that request_id.
  json request(json body, std::chrono::milliseconds timeout = 10s) {
    if (!body.contains("request_id")) body["request_id"] = numbered("r", ++counter_);
    if (!body.contains("user")) body["user"] = user_;
    sendFrames(proto::encodeEnvelope(body));
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      auto frames = recvReplyFrames(std::max(left, 0ms));
      if (!frames) throw std::runtime_error("no reply to " + body.dump());
      json reply = json::parse((*frames)[1], nullptr, false);
      if (frames->size() > 2) reply["__binary"] = (*frames)[2];
      if (reply.value("request_id", "") == body["request_id"]) return reply;
    }
  }

  /// The next watch event; nullopt on timeout.
  std::optional<json> nextEvent(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (events_.empty()) {
      auto frames = recvRaw(deadline);
      if (!frames) return std::nullopt;
      json body = frames->size() > 1 ? json::parse((*frames)[1], nullptr, false) : json();
      if (body.is_object() && body.value("type", "") == "event") events_.push_back(body);
    }
    json e = events_.front();
    events_.pop_front();
    return e;
  }

  /// Watches every job and returns each one's terminal state (job id -> state) once all are terminal;
  /// throws on timeout.
  std::map<std::string, json> waitTerminal(const std::vector<std::string>& ids,
                                           std::chrono::milliseconds timeout) {
    std::map<std::string, json> done;
    for (const auto& id : ids) {
      json r = request({{"type", "watch"}, {"job_id", id}});
      if (!r.value("ok", false)) throw std::runtime_error("watch failed: " + r.dump());
      const std::string state = r["job"]["state"];
      if (state == "COMPLETED" || state == "FAILED" || state == "CANCELLED") done[id] = r["job"];
    }
    const std::set<std::string> wanted(ids.begin(), ids.end());
    const auto deadline = Clock::now() + timeout;
    while (done.size() < wanted.size()) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left <= 0ms) throw std::runtime_error("timed out; not terminal: " + describeOpen(wanted, done));
      // As PROTOCOL.md 5.6 asks of a client, never wait on events alone: after 5 s of silence, ask.
      auto e = nextEvent(std::min<std::chrono::milliseconds>(left, 5s));
      if (!e) {
        for (const auto& id : wanted) {
          if (done.count(id)) continue;
          json job = request({{"type", "status"}, {"job_id", id}})["job"];
          const std::string state = job.value("state", "");
          if (state == "COMPLETED" || state == "FAILED" || state == "CANCELLED") {
            ++missed_events_;
            std::fprintf(stderr, "test client: %s became %s without an event\n", id.c_str(), state.c_str());
            done[id] = job;
          }
        }
        std::fprintf(stderr, "test client: 5 s without events; open: %s\n",
                     describeOpen(wanted, done).c_str());
        continue;
      }
      const std::string state = (*e)["state"];
      if (state == "COMPLETED" || state == "FAILED" || state == "CANCELLED") done[(*e)["job_id"]] = *e;
    }
    return done;
  }

  /// Waits for an event of `job_id` that satisfies pred; nullopt on timeout.
  template <class Pred>
  std::optional<json> waitEvent(const std::string& job_id, Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      auto e = nextEvent(std::max(left, 0ms));
      if (!e) return std::nullopt;
      if ((*e)["job_id"] == job_id && pred(*e)) return e;
    }
  }

  /// Terminal states learnt from status instead of an event (events lost); 0 when none was lost.
  int missedEvents() const { return missed_events_; }

  std::string submit(const json& config, const std::string& key) {
    json r = request({{"type", "submit"}, {"idempotency_key", key}, {"config", config}});
    if (!r.value("ok", false)) throw std::runtime_error("submit failed: " + r.dump());
    return r["job"]["job_id"];
  }

 private:
  std::optional<std::vector<std::string>> recvRaw(Clock::time_point deadline) {
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::max(left, 0ms));
      if (!(item.revents & ZMQ_POLLIN)) return std::nullopt;
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(socket_, std::back_inserter(parts), zmq::recv_flags::dontwait)) continue;
      std::vector<std::string> frames;
      for (auto& p : parts) frames.emplace_back(p.to_string());
      return frames;
    }
  }

  /// "id STATE attempts=N, ..." of the jobs not yet terminal.
  std::string describeOpen(const std::set<std::string>& wanted, const std::map<std::string, json>& done) {
    std::string out;
    for (const auto& id : wanted) {
      if (done.count(id)) continue;
      json job = request({{"type", "status"}, {"job_id", id}})["job"];
      out += id + " " + job.value("state", "?") + " attempts=" + std::to_string(job.value("attempts", -1)) +
             ", ";
    }
    return out;
  }

  zmq::socket_t socket_;
  std::string user_;
  int missed_events_ = 0;
  int counter_ = 0;
  std::deque<json> events_;
};

/// A tiny sphere column (a few dozen grains): runs in well under a second.
inline json tinySphere(std::uint64_t seed, double t_max_s = 0.02) {
  return {{"grain_model", "sphere"}, {"d_m", 0.002}, {"R_i_over_d", 2}, {"alpha", 1},
          {"t_max_s", t_max_s},      {"seed", seed}};
}

/// The small Voronoi column of the issue: R_i / d = 2.5, alpha = 1.
inline json smallVoronoi(std::uint64_t seed, double t_max_s = 0.05) {
  return {{"grain_model", "voronoi"}, {"d_m", 0.002}, {"R_i_over_d", 2.5}, {"alpha", 1},
          {"t_max_s", t_max_s},       {"seed", seed}};
}

}  // namespace runout::testing
