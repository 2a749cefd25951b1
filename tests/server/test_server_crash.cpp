// runoutd under crashes: kill -9 of the server with running and queued jobs, then a restart (every job
// completes once, none lost, none duplicated); kill -9 of a worker (its job FAILS with the reason, the
// server goes on); SIGTERM (clean shutdown, the running jobs rerun at the next start).
#include <gtest/gtest.h>

#include <csignal>

#include "server/store/job_store.h"
#include "test_server_harness.h"

namespace runout::testing {
namespace {

/// A sphere column of about a second: held "not at rest" (long stop_hold_s) up to t_max_s.
json secondSphere(std::uint64_t seed) {
  json c = tinySphere(seed, 0.5);
  c["stop_hold_s"] = 10.0;
  return c;
}

std::vector<std::string> listIds(TestClient& client, const std::string& state = "") {
  json req = {{"type", "list"}, {"limit", 1000}};
  if (!state.empty()) req["states"] = {state};
  json r = client.request(req);
  std::vector<std::string> ids;
  for (const auto& j : r["jobs"]) ids.push_back(j["job_id"]);
  return ids;
}

TEST(RunoutdCrash, KillNineWithRunningAndQueuedJobsThenRestart) {
  TempDir dir;
  std::vector<std::string> ids;
  {
    ServerProcess server(dir.path(), {"--jobs", "3"});
    zmq::context_t ctx;
    TestClient client(ctx, server.endpoint());
    for (int i = 0; i < 13; ++i) ids.push_back(client.submit(secondSphere(100 + i), numbered("c", i)));
    // Wait until three are RUNNING (watch the first three: they are claimed first).
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(client.request({{"type", "watch"}, {"job_id", ids[i]}})["ok"]);
    int running = 0;
    for (int i = 0; i < 3; ++i) {
      const json first = client.request({{"type", "status"}, {"job_id", ids[i]}})["job"];
      if (first["state"] == "RUNNING") ++running;
    }
    while (running < 3) {
      auto e = client.nextEvent(30s);
      ASSERT_TRUE(e.has_value());
      if ((*e)["kind"] == "state" && (*e)["state"] == "RUNNING") ++running;
    }
    EXPECT_EQ(listIds(client, "RUNNING").size(), 3u);
    EXPECT_EQ(listIds(client, "PENDING").size(), 10u);
    ASSERT_EQ(server.workerPids().size(), 3u);
    server.kill9();
  }
  ServerProcess restarted(dir.path(), {"--jobs", "3"});
  zmq::context_t ctx;
  TestClient client(ctx, restarted.endpoint());
  auto done = client.waitTerminal(ids, 120s);
  ASSERT_EQ(done.size(), 13u);
  for (const auto& [id, e] : done) EXPECT_EQ(e["state"], "COMPLETED") << id << " " << e.dump();
  // None lost, none duplicated: exactly the 13 ids, each COMPLETED once; the interrupted three ran twice.
  auto all = listIds(client);
  EXPECT_EQ(all.size(), 13u);
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()), std::set<std::string>(ids.begin(), ids.end()));
  int rerun = 0;
  for (const auto& id : ids) {
    const json job = client.request({{"type", "status"}, {"job_id", id}})["job"];
    EXPECT_EQ(job["state"], "COMPLETED");
    if (job["attempts"] == 2)
      ++rerun;
    else
      EXPECT_EQ(job["attempts"], 1) << id;
  }
  EXPECT_EQ(rerun, 3);
}

TEST(RunoutdCrash, KillNineOfAWorkerFailsItsJobAndTheServerGoesOn) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1", "--progress-interval-s", "0.2"});
  zmq::context_t ctx;
  TestClient client(ctx, server.endpoint());
  json long_job = tinySphere(5, 60.0);
  long_job["stop_hold_s"] = 10.0;
  const std::string id = client.submit(long_job, "long");
  ASSERT_TRUE(client.request({{"type", "watch"}, {"job_id", id}})["ok"]);
  ASSERT_TRUE(client.waitEvent(
      id, [](const json& e) { return e["kind"] == "progress"; }, 30s));
  const auto pids = server.workerPids();
  ASSERT_EQ(pids.size(), 1u);
  ASSERT_EQ(::kill(pids[0], SIGKILL), 0);
  auto e = client.waitEvent(
      id, [](const json& ev) { return ev["state"] != "RUNNING"; }, 10s);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ((*e)["state"], "FAILED");
  EXPECT_EQ((*e)["error"], "worker killed by signal 9 (SIGKILL)");
  json status = client.request({{"type", "status"}, {"job_id", id}});
  EXPECT_EQ(status["job"]["error"], "worker killed by signal 9 (SIGKILL)");
  // Still serving: a new job runs to completion.
  const std::string next = client.submit(tinySphere(6), "next");
  EXPECT_EQ(client.waitTerminal({next}, 30s)[next]["state"], "COMPLETED");
}

TEST(RunoutdCrash, SigtermRequeuesRunningJobsForTheNextStart) {
  TempDir dir;
  std::vector<std::string> ids;
  {
    ServerProcess server(dir.path(), {"--jobs", "1"});
    zmq::context_t ctx;
    TestClient client(ctx, server.endpoint());
    ids.push_back(client.submit(secondSphere(1), "t1"));
    ids.push_back(client.submit(secondSphere(2), "t2"));
    ASSERT_TRUE(client.request({{"type", "watch"}, {"job_id", ids[0]}})["ok"]);
    if (client.request({{"type", "status"}, {"job_id", ids[0]}})["job"]["state"] != "RUNNING") {
      ASSERT_TRUE(client.waitEvent(
          ids[0], [](const json& e) { return e["state"] == "RUNNING"; }, 30s));
    }
    const int status = server.terminate();
    EXPECT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
  // Requeued on disk already, before any restart.
  {
    auto store = store::JobStore::open(dir.path());
    ASSERT_TRUE(store.ok()) << store.error().describe();
    for (const auto& id : ids) {
      auto job = store->get(id, "alice");
      ASSERT_TRUE(job.ok());
      EXPECT_EQ(job->state, store::JobState::kPending) << id;
    }
  }
  ServerProcess restarted(dir.path(), {"--jobs", "2"});
  zmq::context_t ctx;
  TestClient client(ctx, restarted.endpoint());
  auto done = client.waitTerminal(ids, 60s);
  for (const auto& [id, e] : done) EXPECT_EQ(e["state"], "COMPLETED") << id;
  EXPECT_EQ(client.request({{"type", "status"}, {"job_id", ids[0]}})["job"]["attempts"], 2);
  EXPECT_EQ(client.request({{"type", "status"}, {"job_id", ids[1]}})["job"]["attempts"], 1);
}

}  // namespace
}  // namespace runout::testing
