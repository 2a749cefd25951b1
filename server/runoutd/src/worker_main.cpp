// runout-worker: runs one job attempt for runoutd; with --connect it is a remote worker instead
// (remote_worker.cpp: joins runoutd from another host and runs attempts until stopped). Started by the server
// (fork+exec) with the job's canonical config; connects a DEALER back to the server's worker endpoint,
// reports progress about every --progress-interval-s, stops when told to cancel (its progress callback
// returns false), and sends the final summary. The same binary could run on another host: it needs only the
// endpoint and a folder. Protocol: server/runoutd/worker_protocol.h.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "pipeline/column_job.h"
#include "proto/column_config.h"
#include "remote_worker.h"
#include "server/runoutd/worker_auth.h"
#include "server/runoutd/worker_protocol.h"

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string endpoint, job_id, config, out_dir;
  std::string secret_file;  ///< --secret-file: the attempt's secret in a file (a Slurm job's environment
                            ///< is kept by slurmctld and shown by `scontrol show job --details`)
  std::int64_t attempt = 0;
  double progress_interval_s = 1.0;
  int max_threads = 0;  ///< the job's share of the server's cores (jobs x threads <= cores); 0: no cap
};

bool parseArgs(int argc, char** argv, Args& a) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--endpoint")
      a.endpoint = value;
    else if (flag == "--job-id")
      a.job_id = value;
    else if (flag == "--attempt")
      a.attempt = std::stoll(value);
    else if (flag == "--config")
      a.config = value;
    else if (flag == "--out-dir")
      a.out_dir = value;
    else if (flag == "--progress-interval-s")
      a.progress_interval_s = std::stod(value);
    else if (flag == "--max-threads")
      a.max_threads = std::stoi(value);
    else if (flag == "--secret-file")
      a.secret_file = value;
    else
      return false;
  }
  return !a.endpoint.empty() && !a.job_id.empty() && !a.config.empty() && !a.out_dir.empty();
}

void send(zmq::socket_t& s, const runout::runoutd::WorkerMessage& m) {
  const std::string text = runout::runoutd::encodeWorkerMessage(m);
  s.send(zmq::buffer(runout::runoutd::kWorkerSignature), zmq::send_flags::sndmore);
  s.send(zmq::buffer(text), zmq::send_flags::none);
}

// The secret from --secret-file (its first line), or nullopt when it cannot be read.
std::optional<std::string> secretFromFile(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line) || line.empty()) return std::nullopt;
  return line;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--connect") return runout::runoutd::remoteWorkerMain(argc, argv);
  }
  Args a;
  try {
    if (!parseArgs(argc, argv, a)) {
      std::cerr << "usage: runout-worker --endpoint E --job-id J --attempt N --config FILE --out-dir DIR"
                   " [--progress-interval-s S] [--max-threads N] [--secret-file FILE]\n";
      return 2;
    }
  } catch (const std::exception&) {
    std::cerr << "runout-worker: bad number in arguments\n";
    return 2;
  }
  // The attempt's secret comes in the environment (not argv, which `ps` shows); without it the server
  // would drop every message, so say why and stop.
  // Under Slurm it comes in a file of the job folder instead (mode 0600, the service user's).
  const auto token =
      a.secret_file.empty() ? runout::runoutd::takeWorkerSecretFromEnv() : secretFromFile(a.secret_file);
  if (!token) {
    std::cerr << "runout-worker: " << runout::runoutd::kWorkerSecretEnv << " is not set and no readable"
              << " --secret-file was given (runoutd provides one)\n";
    return 2;
  }
  zmq::context_t ctx(1);
  zmq::socket_t sock(ctx, zmq::socket_type::dealer);
  // No fixed routing id: a peer that connected first with "<job>/<attempt>" could otherwise take it.
  sock.set(zmq::sockopt::linger, 5000);  // the done message must get out before exit
  sock.connect(a.endpoint);
  using runout::runoutd::WorkerMessage;
  auto message = [&](WorkerMessage::Kind kind) {
    WorkerMessage m;
    m.kind = kind;
    m.job_id = a.job_id;
    m.attempt = a.attempt;
    m.token = *token;
    return m;
  };
  WorkerMessage ready = message(WorkerMessage::Kind::kReady);
  ready.pid = static_cast<std::int64_t>(::getpid());
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) == 0) ready.host = host;
  send(sock, ready);

  auto fail = [&](const std::string& why) {
    WorkerMessage done = message(WorkerMessage::Kind::kDone);
    done.status = "error";
    done.message = why;
    send(sock, done);
    std::cerr << "runout-worker " << a.job_id << ": " << why << "\n";
    return 3;
  };
  std::ifstream in(a.config, std::ios::binary);
  if (!in) return fail("cannot read " + a.config);
  std::stringstream text;
  text << in.rdbuf();
  auto config = runout::proto::decodeColumnConfig(text.str());
  if (!config) return fail("config: " + config.error().describe());
  // The server shares its cores between running jobs (docs/server.md, "Cores"): a config asking for every
  // core (0) or for more than this job's share runs on the share. The result does not depend on it (the
  // engine gives the same bits on any thread count), so the cap changes only the speed.
  if (a.max_threads > 0 && (config->threads == 0 || config->threads > a.max_threads)) {
    config->threads = a.max_threads;
  }

  std::optional<Clock::time_point> last_sent;
  runout::engine::RunPhase last_phase = runout::engine::RunPhase::kBuilding;
  bool cancelled = false;
  auto progress = [&](const runout::engine::ColumnProgress& p) {
    // A cancel from the server: stop at this check.
    for (;;) {
      std::vector<zmq::message_t> parts;
      if (!zmq::recv_multipart(sock, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
      if (parts.size() == 2 && runout::runoutd::decodeWorkerCommand(parts[1].to_string_view()) ==
                                   runout::runoutd::WorkerCommand::kCancel) {
        cancelled = true;
      }
    }
    if (cancelled) return false;
    const auto now = Clock::now();
    // A new phase is reported at once, so a watcher sees settling start even with a long interval; the
    // analysing phase's few reports (one per output step) all go, so the record ends at its last one.
    if (!last_sent || p.phase != last_phase || p.phase == runout::engine::RunPhase::kAnalysing ||
        now - *last_sent >= std::chrono::duration<double>(a.progress_interval_s)) {
      last_sent = now;
      last_phase = p.phase;
      WorkerMessage m = message(WorkerMessage::Kind::kProgress);
      m.progress.fraction = p.fraction;
      m.progress.time_s = p.time_s;
      m.progress.kinetic_energy_J = p.kinetic_energy_J;
      m.steps = static_cast<std::int64_t>(p.steps);
      m.progress.eta_s = p.eta_s;
      m.progress.phase = std::string(runout::engine::runPhaseName(p.phase));
      m.progress.phase_fraction = p.phase_fraction;
      m.progress.phase_eta_s = p.phase_eta_s;
      m.progress.phase_time_s = p.phase_time_s;
      m.progress.phase_estimate = std::string(p.estimate);
      send(sock, m);
    }
    return true;
  };
  // Checks run more often than reports, so a cancel takes effect well within a second.
  const double check_interval_s = std::min(0.2, a.progress_interval_s);
  // Past RLIMIT_AS (runoutd sets it from --max-job-memory-bytes and the job's grain estimate) an
  // allocation throws: that is the job's readable error, not a crash.
  auto memoryLimit = [] {
    rlimit as{};
    ::getrlimit(RLIMIT_AS, &as);
    return as.rlim_cur == RLIM_INFINITY
               ? std::string("none")
               : std::to_string(static_cast<unsigned long long>(as.rlim_cur >> 20)) + " MiB";
  };
  auto outOfMemory = [&] {
    return fail("out of memory: the run needed more than the worker's memory limit (" + memoryLimit() +
                " of address space; runoutd --max-job-memory-bytes)");
  };
  runout::Result<nlohmann::json> summary = nlohmann::json(nullptr);
  try {
    summary = runout::pipeline::runColumnJob(*config, a.out_dir, progress, check_interval_s);
  } catch (const std::bad_alloc&) {
    return outOfMemory();
  }
  if (!summary && summary.error().message.find("bad_alloc") != std::string::npos) return outOfMemory();
  if (!summary) return fail(summary.error().describe());
  WorkerMessage done = message(WorkerMessage::Kind::kDone);
  done.status = summary->value("status", "failed");
  done.message = summary->value("message", "");
  done.summary = *summary;
  send(sock, done);
  return 0;
}
