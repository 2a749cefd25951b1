// runout_service_bench: latency of `status` requests (p50, p99) and throughput of `submit` against a real
// runoutd, with N concurrent clients (DEALER sockets, one thread each). Not a test: the numbers depend on
// the machine (submit is one fsynced SQLite transaction each). Starts its own runoutd with --jobs 0
// (queue only, so no simulation competes for the CPU) in a temporary data directory, unless --endpoint
// names a running server.
//
//   runout_service_bench [--clients 10] [--status 2000] [--submits 200] [--endpoint tcp://...]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "proto/envelope.h"

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

json request(zmq::socket_t& s, const json& body) {
  const auto frames = runout::proto::encodeEnvelope(body);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    s.send(zmq::buffer(frames[i]), i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
  for (;;) {
    std::vector<zmq::message_t> parts;
    if (!zmq::recv_multipart(s, std::back_inserter(parts))) continue;
    if (parts.size() < 2) continue;
    json reply = json::parse(parts[1].to_string_view(), nullptr, false);
    if (reply.value("request_id", "") == body["request_id"]) return reply;
  }
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  int clients = 10, n_status = 2000, n_submit = 200;
  std::string endpoint;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string f = argv[i];
    if (f == "--clients")
      clients = std::atoi(argv[i + 1]);
    else if (f == "--status")
      n_status = std::atoi(argv[i + 1]);
    else if (f == "--submits")
      n_submit = std::atoi(argv[i + 1]);
    else if (f == "--endpoint")
      endpoint = argv[i + 1];
  }
  pid_t server = -1;
  std::string data_dir;
  if (endpoint.empty()) {
    char tmpl[] = "/tmp/runout-bench-XXXXXX";
    data_dir = ::mkdtemp(tmpl);
    int fds[2];
    if (::pipe(fds) != 0) return 1;
    server = ::fork();
    if (server == 0) {
      ::dup2(fds[1], 1);
      ::execl(RUNOUTD_PATH, RUNOUTD_PATH, "--bind", "tcp://127.0.0.1:0", "--data-dir", data_dir.c_str(),
              "--jobs", "0", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(fds[1]);
    char c;
    while (::read(fds[0], &c, 1) == 1 && c != '\n') endpoint += c;
  }
  std::cout << "runoutd at " << endpoint << ", " << clients << " clients\n";

  zmq::context_t ctx(2);
  const json config = {
      {"grain_model", "sphere"}, {"d_m", 0.002}, {"R_i_over_d", 2}, {"alpha", 1}, {"t_max_s", 0.01}};
  // One job to ask the status of.
  std::string job_id;
  {
    zmq::socket_t s(ctx, zmq::socket_type::dealer);
    s.connect(endpoint);
    json r = request(s, {{"type", "submit"},
                         {"request_id", "r0"},
                         {"user", "bench"},
                         {"idempotency_key", "k0"},
                         {"config", config}});
    job_id = r["job"]["job_id"];
  }

  auto phase = [&](const char* name, int per_client, bool submit) {
    std::vector<std::vector<double>> lat(clients);
    std::atomic<int> ready{0};
    std::vector<std::thread> threads;
    const auto t0 = Clock::now();
    for (int c = 0; c < clients; ++c) {
      threads.emplace_back([&, c] {
        zmq::socket_t s(ctx, zmq::socket_type::dealer);
        s.connect(endpoint);
        ++ready;
        for (int i = 0; i < per_client; ++i) {
          char rid[64];
          std::snprintf(rid, sizeof rid, "c%d-%d", c, i);
          json body = {{"type", submit ? "submit" : "status"}, {"request_id", rid}, {"user", "bench"}};
          if (submit) {
            json cfg = config;
            cfg["seed"] = c * 1000000 + i + 1;
            body["config"] = cfg;
            char key[96];
            std::snprintf(key, sizeof key, "%s-%d-%d", name, c, i);
            body["idempotency_key"] = key;
          } else {
            body["job_id"] = job_id;
          }
          const auto a = Clock::now();
          json r = request(s, body);
          lat[c].push_back(std::chrono::duration<double, std::milli>(Clock::now() - a).count());
          if (!r.value("ok", false)) std::cerr << "error: " << r.dump() << "\n";
        }
      });
    }
    for (auto& t : threads) t.join();
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    std::vector<double> all;
    for (auto& v : lat) all.insert(all.end(), v.begin(), v.end());
    std::printf("%-7s %6zu requests in %.2f s: %.0f req/s, latency p50 %.3f ms, p99 %.3f ms\n", name,
                all.size(), wall, static_cast<double>(all.size()) / wall, percentile(all, 0.50),
                percentile(all, 0.99));
  };
  phase("status", std::max(1, n_status / clients), false);
  phase("submit", std::max(1, n_submit / clients), true);

  if (server > 0) {
    ::kill(server, SIGTERM);
    int st = 0;
    ::waitpid(server, &st, 0);
    std::filesystem::remove_all(data_dir);
  }
  return 0;
}
