// runout-worker: runs one job attempt for runoutd. Started by the server (fork+exec) with the job's
// canonical config; connects a DEALER back to the server's worker endpoint, reports progress about
// every --progress-interval-s, stops when told to cancel (its progress callback returns false), and
// sends the final summary. The same binary could run on another host: it needs only the endpoint and a
// folder. Protocol: server/runoutd/worker_protocol.h.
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
#include "server/runoutd/worker_auth.h"
#include "server/runoutd/worker_protocol.h"

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string endpoint, job_id, config, out_dir;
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
    else
      return false;
  }
  return !a.endpoint.empty() && !a.job_id.empty() && !a.config.empty() && !a.out_dir.empty();
}

void send(zmq::socket_t& s, const json& body) {
  const std::string text = body.dump(-1, ' ', false, json::error_handler_t::replace);
  s.send(zmq::buffer(runout::runoutd::kWorkerSignature), zmq::send_flags::sndmore);
  s.send(zmq::buffer(text), zmq::send_flags::none);
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  try {
    if (!parseArgs(argc, argv, a)) {
      std::cerr << "usage: runout-worker --endpoint E --job-id J --attempt N --config FILE --out-dir DIR"
                   " [--progress-interval-s S] [--max-threads N]\n";
      return 2;
    }
  } catch (const std::exception&) {
    std::cerr << "runout-worker: bad number in arguments\n";
    return 2;
  }
  // The attempt's secret comes in the environment (not argv, which `ps` shows); without it the server
  // would drop every message, so say why and stop.
  const auto token = runout::runoutd::takeWorkerSecretFromEnv();
  if (!token) {
    std::cerr << "runout-worker: " << runout::runoutd::kWorkerSecretEnv << " is not set (runoutd sets it)\n";
    return 2;
  }
  zmq::context_t ctx(1);
  zmq::socket_t sock(ctx, zmq::socket_type::dealer);
  // No fixed routing id: a peer that connected first with "<job>/<attempt>" could otherwise take it.
  sock.set(zmq::sockopt::linger, 5000);  // the done message must get out before exit
  sock.connect(a.endpoint);
  const json base = {{"job_id", a.job_id}, {"attempt", a.attempt}, {"token", *token}};
  auto message = [&](const char* type) {
    json m = base;
    m["type"] = type;
    return m;
  };
  json ready = message("ready");
  ready["pid"] = static_cast<std::int64_t>(::getpid());
  send(sock, ready);

  auto fail = [&](const std::string& why) {
    json done = message("done");
    done["status"] = "error";
    done["message"] = why;
    done["summary"] = nullptr;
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
      if (parts.size() == 2 && parts[1].to_string().find("\"cancel\"") != std::string::npos) cancelled = true;
    }
    if (cancelled) return false;
    const auto now = Clock::now();
    // A new phase is reported at once, so a watcher sees settling start even with a long interval; the
    // analysing phase's few reports (one per output step) all go, so the record ends at its last one.
    if (!last_sent || p.phase != last_phase || p.phase == runout::engine::RunPhase::kAnalysing ||
        now - *last_sent >= std::chrono::duration<double>(a.progress_interval_s)) {
      last_sent = now;
      last_phase = p.phase;
      auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
      json m = message("progress");
      m["fraction"] = p.fraction;
      m["time_s"] = p.time_s;
      m["kinetic_energy_J"] = p.kinetic_energy_J;
      m["steps"] = p.steps;
      m["eta_s"] = opt(p.eta_s);
      m["phase"] = runout::engine::runPhaseName(p.phase);
      m["phase_fraction"] = opt(p.phase_fraction);
      m["phase_eta_s"] = opt(p.phase_eta_s);
      m["phase_time_s"] = p.phase_time_s;
      m["phase_estimate"] = p.estimate;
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
  json done = message("done");
  done["status"] = summary->value("status", "failed");
  done["message"] = summary->value("message", "");
  done["summary"] = *summary;
  send(sock, done);
  return 0;
}
