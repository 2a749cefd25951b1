// `runout-worker --connect ENDPOINT`: a remote worker (docs/server.md "Remote workers"). One long-lived
// process on another host joins runoutd's worker channel (CURVE with --key and --server-key when the
// server lists worker keys), announces its cores, runs the attempts the server hands it (each in a
// thread of its own with the same pipeline as a local worker: pipeline::runColumnJob), streams their
// progress, uploads their files in checksummed chunks and then reports done. Protocol:
// remote_protocol.h and worker_protocol.h.
//
// Why threads and not a child process per attempt as runoutd's local backend does: the attempts share
// this process's one authenticated connection (one CURVE key, one session), so their messages must go
// through one socket owner; the engine keeps no mutable global state (its scratch is thread_local), so
// two runs in two threads give the same bits as in two processes (the remote test compares them).
// Given up: a per-attempt RLIMIT_AS (it is per process); a run that exhausts the host's memory ends the
// worker, and its attempts are requeued like those of any worker that vanished.
#include "remote_worker.h"

#include <signal.h>
#include <sodium.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "pipeline/column_job.h"
#include "proto/column_config.h"
#include "proto/key_file.h"
#include "server/runoutd/remote_protocol.h"
#include "server/runoutd/worker_protocol.h"
#include "shared/base/hex.h"

namespace runout::runoutd {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

std::atomic<bool> g_stop{false};
extern "C" void onStopSignal(int) { g_stop = true; }

struct Args {
  std::string endpoint, key_file, server_key, work_dir, name;
  int cores = 0;
  double upload_rate_bytes_s = 0;  ///< 0: as fast as the network takes it
};

const char* kUsage =
    "usage: runout-worker --connect ENDPOINT [--key FILE] [--server-key FILE|Z85] [--cores N]\n"
    "                     [--work-dir DIR] [--name NAME] [--upload-rate-bytes-s N]\n"
    "  --connect     runoutd's worker channel (its remote.listen), e.g. tcp://10.1.0.5:7200\n"
    "  --key         this worker's CURVE keypair (runout keygen --out FILE); its public key must be in\n"
    "                the server's remote.worker_keys. Without it the connection is plain (a server on\n"
    "                a trusted network without worker keys)\n"
    "  --server-key  the server's public key: its server.pub file, or the 40-character Z85 key\n"
    "  --cores       cores offered (default: all this process may use); jobs x threads <= cores\n"
    "  --work-dir    where runs write their files before the upload (default ./runout-worker-work)\n"
    "  --name        the name runoutd shows in manifests and logs (default: the host name)\n"
    "  --upload-rate-bytes-s  cap on the upload rate (default: none)\n";

Result<Args> parseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Error{ErrorCode::kInvalidArgument, flag + " needs a value", ""};
    const std::string value = argv[++i];
    try {
      if (flag == "--connect") {
        a.endpoint = value;
      } else if (flag == "--key") {
        a.key_file = value;
      } else if (flag == "--server-key") {
        a.server_key = value;
      } else if (flag == "--cores") {
        a.cores = std::stoi(value);
        if (a.cores < 1 || a.cores > 4096) throw std::out_of_range("cores");
      } else if (flag == "--work-dir") {
        a.work_dir = value;
      } else if (flag == "--name") {
        a.name = value;
      } else if (flag == "--upload-rate-bytes-s") {
        a.upload_rate_bytes_s = std::stod(value);
        if (a.upload_rate_bytes_s < 0) throw std::out_of_range("rate");
      } else {
        return Error{ErrorCode::kInvalidArgument, "unknown option " + flag, ""};
      }
    } catch (const std::exception&) {
      return Error{ErrorCode::kInvalidArgument,
                   flag + ": bad value " + value + " (--cores: 1-4096; --upload-rate-bytes-s: >= 0)", ""};
    }
  }
  if (a.endpoint.empty()) return Error{ErrorCode::kInvalidArgument, "--connect ENDPOINT is required", ""};
  if (!a.key_file.empty() && a.server_key.empty()) {
    return Error{ErrorCode::kInvalidArgument, "--key needs --server-key (the server's server.pub)", ""};
  }
  if (a.cores == 0) a.cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (a.work_dir.empty()) a.work_dir = "runout-worker-work";
  if (a.name.empty()) {
    char host[256] = {};
    a.name = ::gethostname(host, sizeof host - 1) == 0 ? host : "worker";
  }
  return a;
}

/// One file of an attempt's upload.
struct FileUp {
  std::string name;
  std::uint64_t size = 0;
  std::string sha256;
  bool committed = false;
};

/// One attempt held by this worker.
struct Job {
  std::string identity, job_id, token, dir;
  std::int64_t attempt = 0;
  int threads = 1;
  double progress_interval_s = 1;
  std::uint64_t max_files = 0, max_output_bytes = 0;
  double max_wall_s = 0;  // --max-job-wall-s of the server; 0: none
  std::atomic<bool> cancel{false};
  std::atomic<bool> over_limit{false};  // the run passed max_wall_s and was stopped here
  std::atomic<bool> finished{false};
  std::mutex mu;                      // guards outbox and the result, written by the run's thread
  std::vector<WorkerMessage> outbox;  // progress reports for the main thread to send
  std::optional<json> summary;        // the run's summary; unset: the run failed with `error`
  std::string error;
  std::thread thread;
  enum class Stage { kRunning, kUploading, kDone } stage = Stage::kRunning;
  std::vector<FileUp> files;
  std::size_t file_index = 0;
  std::uint64_t acked = 0;    // bytes of the current file the server holds
  bool end_sent = false;      // file_end of the current file sent at `acked`
  bool awaiting = false;      // a chunk, file_end or done is in flight
  Clock::time_point sent_at;  // when it went
  WorkerMessage done;         // the final report, sent once the files are in
  int done_tries = 0;
};

Result<std::string> fileSha256(const std::string& path, std::uint64_t& size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{ErrorCode::kIo, "cannot read " + path, ""};
  crypto_hash_sha256_state st;
  crypto_hash_sha256_init(&st);
  std::vector<char> buf(1 << 16);
  size = 0;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto n = in.gcount();
    if (n <= 0) break;
    crypto_hash_sha256_update(&st, reinterpret_cast<const unsigned char*>(buf.data()),
                              static_cast<std::size_t>(n));
    size += static_cast<std::uint64_t>(n);
  }
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256_final(&st, digest);
  return toHex(digest);
}

class RemoteWorker {
 public:
  explicit RemoteWorker(Args args) : a_(std::move(args)) {}
  int run();

 private:
  void connect();
  void sendJson(const std::string& json_frame, const std::string* data = nullptr);
  void sendControl(RemoteControl::Kind kind);
  void onServer(const ServerMessage& m);
  void startJob(const ServerMessage& m);
  void step(Job& job);
  void stepUpload(Job& job);
  void dropAll(const char* why);
  WorkerMessage message(const Job& job, WorkerMessage::Kind kind) const {
    WorkerMessage m;
    m.kind = kind;
    m.job_id = job.job_id;
    m.attempt = job.attempt;
    m.token = job.token;
    return m;
  }
  int usedCores() const {
    int n = 0;
    for (const auto& [id, j] : jobs_) n += j->threads;
    return n;
  }

  Args a_;
  zmq::context_t ctx_{1};
  std::unique_ptr<zmq::socket_t> sock_;
  std::string session_, session_secret_;
  bool welcomed_ = false;
  double heartbeat_s_ = 5;
  std::uint64_t max_chunk_bytes_ = 1 << 20;
  Clock::time_point hello_at_, heartbeat_at_, next_chunk_at_;
  std::map<std::string, std::unique_ptr<Job>> jobs_;
};

void RemoteWorker::connect() {
  sock_ = std::make_unique<zmq::socket_t>(ctx_, zmq::socket_type::dealer);
  sock_->set(zmq::sockopt::linger, 2000);
  sock_->set(zmq::sockopt::reconnect_ivl, 200);
  // A connection that stops answering is closed and made again (the server takes the new one by the
  // session secret; uploads go on from the offset it holds).
  sock_->set(zmq::sockopt::heartbeat_ivl, 2000);
  sock_->set(zmq::sockopt::heartbeat_timeout, 6000);
  if (!a_.key_file.empty()) {
    auto key = proto::readKeyFile(a_.key_file, proto::KeyNeed::kSecret);
    if (!key) throw std::runtime_error(key.error().describe());
    std::string server = a_.server_key;
    if (!proto::isZ85Key(server)) {
      auto pub = proto::readKeyFile(server, proto::KeyNeed::kPublicOnly);
      if (!pub) throw std::runtime_error("--server-key: " + pub.error().describe());
      server = pub->public_key;
    }
    sock_->set(zmq::sockopt::curve_serverkey, server);
    sock_->set(zmq::sockopt::curve_publickey, key->public_key);
    sock_->set(zmq::sockopt::curve_secretkey, *key->secret_key);
  }
  sock_->connect(a_.endpoint);
}

void RemoteWorker::sendJson(const std::string& json_frame, const std::string* data) {
  // DONTWAIT: with the server away the queue fills up to the high-water mark and then drops; what
  // matters is resent (hello, heartbeats, chunks and done on their timeouts).
  try {
    if (!sock_->send(zmq::buffer(kWorkerSignature), zmq::send_flags::sndmore | zmq::send_flags::dontwait))
      return;
    sock_->send(zmq::buffer(json_frame), data ? zmq::send_flags::sndmore : zmq::send_flags::none);
    if (data) sock_->send(zmq::buffer(*data), zmq::send_flags::none);
  } catch (const zmq::error_t&) {
  }
}

void RemoteWorker::sendControl(RemoteControl::Kind kind) {
  RemoteControl c;
  c.kind = kind;
  c.session = session_;
  c.session_secret = session_secret_;
  c.name = a_.name;
  c.cores = a_.cores;
  for (const auto& [id, j] : jobs_) c.running.push_back(id);
  sendJson(encodeRemoteControl(c));
}

void RemoteWorker::dropAll(const char* why) {
  if (!jobs_.empty())
    std::cerr << "runout-worker: dropping " << jobs_.size() << " attempt(s): " << why << "\n";
  for (auto& [id, j] : jobs_) j->cancel = true;
  for (auto& [id, j] : jobs_) {
    if (j->thread.joinable()) j->thread.join();
    std::error_code ec;
    fs::remove_all(j->dir, ec);
  }
  jobs_.clear();
}

void RemoteWorker::startJob(const ServerMessage& m) {
  const std::string identity = workerIdentity(m.job_id, m.attempt);
  if (jobs_.count(identity) != 0) return;  // an assign sent again: it is running
  if (usedCores() + m.threads > a_.cores) {
    RemoteControl r;
    r.kind = RemoteControl::Kind::kReject;
    r.session = session_;
    r.session_secret = session_secret_;
    r.job_id = m.job_id;
    r.attempt = m.attempt;
    r.message = "it needs " + std::to_string(m.threads) + " core(s), " +
                std::to_string(a_.cores - usedCores()) + " free";
    sendJson(encodeRemoteControl(r));
    return;
  }
  auto job = std::make_unique<Job>();
  job->identity = identity;
  job->job_id = m.job_id;
  job->attempt = m.attempt;
  job->token = m.token;
  job->threads = m.threads;
  job->progress_interval_s = std::clamp(m.progress_interval_s, 0.05, 60.0);
  job->max_files = m.max_files;
  job->max_output_bytes = m.max_output_bytes;
  job->max_wall_s = m.max_wall_s > 0 ? m.max_wall_s : 0;  // NaN and negatives: none
  job->dir = (fs::path(a_.work_dir) / (m.job_id + "-" + std::to_string(m.attempt))).string();
  std::error_code ec;
  fs::remove_all(job->dir, ec);
  fs::create_directories(job->dir, ec);
  WorkerMessage ready = message(*job, WorkerMessage::Kind::kReady);
  ready.pid = static_cast<std::int64_t>(::getpid());
  ready.host = a_.name;
  sendJson(encodeWorkerMessage(ready));
  auto config = proto::decodeColumnConfig(m.config);
  Job* raw = job.get();
  if (!config) {
    raw->error = "config: " + config.error().describe();
    raw->finished = true;
  } else {
    // The server gave this attempt `threads` of this worker's cores; the result does not depend on it.
    config->threads = m.threads;
    raw->thread = std::thread([raw, cfg = *config] {
      std::optional<Clock::time_point> last_sent;
      engine::RunPhase last_phase = engine::RunPhase::kBuilding;
      // The wall-time limit holds here as it does for a local worker (runoutd kills that one at the
      // limit): checked at each progress call, every 0.2 s at most, and runoutd stops an attempt that
      // runs past it plus a grace anyway (a worker of an older build, a stuck one).
      std::optional<Clock::time_point> deadline;
      if (raw->max_wall_s > 0) {
        deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(std::min(raw->max_wall_s, 1e9)));
      }
      auto progress = [&](const engine::ColumnProgress& p) {
        if (raw->cancel) return false;
        const auto now = Clock::now();
        if (deadline && now >= *deadline) {
          raw->over_limit = true;
          return false;
        }
        if (!last_sent || p.phase != last_phase || p.phase == engine::RunPhase::kAnalysing ||
            now - *last_sent >= std::chrono::duration<double>(raw->progress_interval_s)) {
          last_sent = now;
          last_phase = p.phase;
          WorkerMessage m;
          m.kind = WorkerMessage::Kind::kProgress;
          m.progress.fraction = p.fraction;
          m.progress.time_s = p.time_s;
          m.progress.kinetic_energy_J = p.kinetic_energy_J;
          m.steps = static_cast<std::int64_t>(p.steps);
          m.progress.eta_s = p.eta_s;
          m.progress.phase = std::string(engine::runPhaseName(p.phase));
          m.progress.phase_fraction = p.phase_fraction;
          m.progress.phase_eta_s = p.phase_eta_s;
          m.progress.phase_time_s = p.phase_time_s;
          m.progress.phase_estimate = std::string(p.estimate);
          std::lock_guard<std::mutex> lock(raw->mu);
          raw->outbox.push_back(std::move(m));
        }
        return true;
      };
      Result<json> summary = json(nullptr);
      try {
        summary = pipeline::runColumnJob(cfg, raw->dir, progress, std::min(0.2, raw->progress_interval_s));
      } catch (const std::bad_alloc&) {
        summary = Error{ErrorCode::kInternal, "out of memory on the remote worker", ""};
      }
      {
        std::lock_guard<std::mutex> lock(raw->mu);
        if (summary) {
          raw->summary = *summary;
        } else {
          raw->error = summary.error().describe();
        }
      }
      raw->finished = true;
    });
  }
  jobs_[identity] = std::move(job);
}

void RemoteWorker::onServer(const ServerMessage& m) {
  switch (m.kind) {
    case ServerMessage::Kind::kWelcome:
      if (!m.resumed) {
        // A new session (first hello), or the server no longer knows ours: the attempts we hold were
        // requeued there, so they stop here.
        dropAll("the server does not know this worker's session (its attempts were requeued)");
        if (m.session.empty()) {
          session_.clear();
          session_secret_.clear();
          welcomed_ = false;
          sendControl(RemoteControl::Kind::kHello);
          hello_at_ = Clock::now();
          return;
        }
      }
      if (!welcomed_ || session_ != m.session) {
        std::cerr << "runout-worker: joined " << a_.endpoint << " as " << m.session << " with " << a_.cores
                  << " core(s)" << (m.resumed ? " (resumed)" : "") << "\n";
      }
      session_ = m.session;
      session_secret_ = m.session_secret;
      welcomed_ = true;
      heartbeat_s_ = std::clamp(m.heartbeat_s, 0.1, 600.0);
      if (m.max_chunk_bytes > 0) max_chunk_bytes_ = m.max_chunk_bytes;
      break;
    case ServerMessage::Kind::kAssign:
      if (welcomed_) startJob(m);
      break;
    case ServerMessage::Kind::kCancel:
    case ServerMessage::Kind::kRefused: {
      const auto it = jobs_.find(workerIdentity(m.job_id, m.attempt));
      if (it == jobs_.end()) break;
      if (m.kind == ServerMessage::Kind::kRefused) {
        std::cerr << "runout-worker: " << it->first << ": " << m.message << "\n";
      }
      Job& j = *it->second;
      j.cancel = true;
      if (j.stage != Job::Stage::kRunning || m.kind == ServerMessage::Kind::kRefused) {
        // Past its run: the server has given it up; nothing more to send.
        if (j.thread.joinable()) j.thread.join();
        std::error_code ec;
        fs::remove_all(j.dir, ec);
        jobs_.erase(it);
      }
      break;
    }
    case ServerMessage::Kind::kAck: {
      const auto it = jobs_.find(workerIdentity(m.job_id, m.attempt));
      if (it == jobs_.end()) break;
      Job& j = *it->second;
      if (m.done) {
        std::error_code ec;
        fs::remove_all(j.dir, ec);
        if (j.thread.joinable()) j.thread.join();
        jobs_.erase(it);
        break;
      }
      if (j.stage != Job::Stage::kUploading || j.file_index >= j.files.size() ||
          j.files[j.file_index].name != m.file) {
        break;
      }
      // The offset the server holds is the truth: after a resend, a lost ack or a bad chunk the
      // upload goes on from there.
      j.acked = m.offset;
      j.awaiting = false;
      j.end_sent = false;
      if (m.committed) {
        j.files[j.file_index].committed = true;
        ++j.file_index;
        j.acked = 0;
      }
      break;
    }
  }
}

void RemoteWorker::stepUpload(Job& j) {
  const auto now = Clock::now();
  // Nothing comes back within 3 s (a reconnect, a lost message): send the same thing again; the server's
  // answer is the same either way (it holds or takes the chunk at `acked`).
  if (j.awaiting && now - j.sent_at < std::chrono::seconds(3)) return;
  if (j.file_index >= j.files.size()) {
    j.done.files.clear();
    for (const auto& f : j.files) j.done.files.push_back(f.name);
    if (j.awaiting && ++j.done_tries > 20) {  // a minute without the ack: the server gave it up
      j.stage = Job::Stage::kDone;
      return;
    }
    sendJson(encodeWorkerMessage(j.done));
    j.awaiting = true;
    j.sent_at = now;
    return;
  }
  if (now < next_chunk_at_) return;
  FileUp& f = j.files[j.file_index];
  if (j.acked >= f.size) {
    WorkerMessage end = message(j, WorkerMessage::Kind::kFileEnd);
    end.file = f.name;
    end.size = f.size;
    end.sha256 = f.sha256;
    sendJson(encodeWorkerMessage(end));
    j.end_sent = true;
  } else {
    const std::uint64_t n = std::min<std::uint64_t>(max_chunk_bytes_, f.size - j.acked);
    std::string data(n, '\0');
    std::ifstream in(fs::path(j.dir) / f.name, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(j.acked));
    in.read(data.data(), static_cast<std::streamsize>(n));
    if (static_cast<std::uint64_t>(in.gcount()) != n) {
      j.error = "cannot read " + f.name + " for the upload";
      j.files.clear();
      j.done = message(j, WorkerMessage::Kind::kDone);
      j.done.status = "error";
      j.done.message = j.error;
      return;
    }
    WorkerMessage c = message(j, WorkerMessage::Kind::kChunk);
    c.file = f.name;
    c.offset = j.acked;
    c.sha256 = sha256Hex(data);
    sendJson(encodeWorkerMessage(c), &data);
    if (a_.upload_rate_bytes_s > 0) {
      next_chunk_at_ = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                 static_cast<double>(n) / a_.upload_rate_bytes_s));
    }
  }
  j.awaiting = true;
  j.sent_at = now;
}

void RemoteWorker::step(Job& j) {
  std::vector<WorkerMessage> out;
  {
    std::lock_guard<std::mutex> lock(j.mu);
    out.swap(j.outbox);
  }
  for (auto& m : out) {
    m.job_id = j.job_id;
    m.attempt = j.attempt;
    m.token = j.token;
    sendJson(encodeWorkerMessage(m));
  }
  if (j.stage == Job::Stage::kRunning && j.finished) {
    if (j.thread.joinable()) j.thread.join();
    j.done = message(j, WorkerMessage::Kind::kDone);
    if (j.over_limit) {
      // Stopped for its limit: FAILED like a local worker killed at it, its files not wanted.
      std::ostringstream why;
      why << "the job ran longer than the wall-time limit of " << j.max_wall_s
          << " s (--max-job-wall-s) and was stopped by its remote worker " << a_.name;
      j.done.status = "failed";
      j.done.message = why.str();
    } else if (!j.summary) {
      j.done.status = "error";
      j.done.message = j.error;
    } else {
      j.done.status = j.summary->value("status", "failed");
      j.done.message = j.summary->value("message", "");
      j.done.summary = *j.summary;
      // A cancelled run's files are not wanted; every other run's are uploaded before its done.
      if (j.done.status != "cancelled") {
        std::error_code ec;
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(j.dir, ec)) {
          const std::string name = e.path().filename().string();
          if (e.is_regular_file() && isUploadableName(name) && name.find(".tmp.") == std::string::npos) {
            names.push_back(name);
          }
        }
        std::sort(names.begin(), names.end());
        for (const auto& name : names) {
          FileUp f;
          f.name = name;
          auto sha = fileSha256((fs::path(j.dir) / name).string(), f.size);
          if (!sha) continue;
          f.sha256 = *sha;
          j.files.push_back(f);
        }
      }
    }
    j.stage = Job::Stage::kUploading;
  }
  if (j.stage == Job::Stage::kUploading) stepUpload(j);
}

int RemoteWorker::run() {
  try {
    connect();
  } catch (const std::exception& e) {
    std::cerr << "runout-worker: " << e.what() << "\n";
    return 2;
  }
  std::error_code ec;
  fs::create_directories(a_.work_dir, ec);
  sendControl(RemoteControl::Kind::kHello);
  hello_at_ = heartbeat_at_ = Clock::now();
  while (!g_stop) {
    zmq::pollitem_t item{sock_->handle(), 0, ZMQ_POLLIN, 0};
    try {
      zmq::poll(&item, 1, std::chrono::milliseconds(50));
    } catch (const zmq::error_t& e) {
      if (e.num() != EINTR) throw;
    }
    for (int budget = 0; budget < 1000; ++budget) {
      std::vector<zmq::message_t> parts;
      try {
        if (!zmq::recv_multipart(*sock_, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
      } catch (const zmq::error_t&) {
        break;
      }
      if (parts.size() != 2 || parts[0].to_string_view() != kWorkerSignature) continue;
      if (auto m = decodeServerMessage(parts[1].to_string_view())) onServer(*m);
    }
    const auto now = Clock::now();
    if (!welcomed_) {
      // No answer yet (the server is down or restarting): say hello again every 2 s.
      if (now - hello_at_ > std::chrono::seconds(2)) {
        sendControl(RemoteControl::Kind::kHello);
        hello_at_ = now;
      }
      continue;
    }
    for (auto it = jobs_.begin(); it != jobs_.end();) {
      step(*it->second);
      if (it->second->stage == Job::Stage::kDone) {
        fs::remove_all(it->second->dir, ec);
        it = jobs_.erase(it);
      } else {
        ++it;
      }
    }
    if (now - heartbeat_at_ >= std::chrono::duration<double>(heartbeat_s_)) {
      sendControl(RemoteControl::Kind::kHeartbeat);
      heartbeat_at_ = now;
    }
  }
  // SIGTERM/SIGINT: say bye first, so the server requeues the attempts now rather than after the
  // heartbeat timeout (a run can take a while to reach its next cancel check), then stop the runs.
  if (welcomed_) sendControl(RemoteControl::Kind::kBye);
  for (auto& [id, j] : jobs_) j->cancel = true;
  for (auto& [id, j] : jobs_) {
    if (j->thread.joinable()) j->thread.join();
    fs::remove_all(j->dir, ec);
  }
  std::cerr << "runout-worker: stopped (" << jobs_.size() << " attempt(s) handed back)\n";
  jobs_.clear();
  sock_.reset();  // linger: the bye goes out
  return 0;
}

}  // namespace

int remoteWorkerMain(int argc, char** argv) {
  auto args = parseArgs(argc, argv);
  if (!args) {
    std::cerr << "runout-worker: " << args.error().message << "\n" << kUsage;
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGINT, &sa, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
  if (sodium_init() < 0) {
    std::cerr << "runout-worker: libsodium cannot start\n";
    return 1;
  }
  RemoteWorker worker(std::move(*args));
  return worker.run();
}

}  // namespace runout::runoutd
