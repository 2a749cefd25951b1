// runoutd end to end: submit, watch, result and fetch of a small Voronoi column, a sweep, cancel of a
// running job, 100 small submissions, the result cache and per-user isolation. Real runoutd and
// runout-worker processes over tcp://127.0.0.1 (port 0).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "test_server_harness.h"

namespace runout::testing {
namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A sphere column that runs for many seconds (it is held "not at rest" by a long stop_hold_s).
json longSphere(std::uint64_t seed) {
  json c = tinySphere(seed, 60.0);
  c["stop_hold_s"] = 10.0;
  return c;
}

TEST(RunoutdJobs, SubmitWatchResultFetchVoronoi) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "2", "--progress-interval-s", "0.2"});
  // The endpoint file holds what the server printed.
  EXPECT_EQ(readFile(dir.path() + "/endpoint"), server.endpoint() + "\n");
  zmq::context_t ctx;
  TestClient client(ctx, server.endpoint());

  json hello = client.request({{"type", "hello"}, {"protocol_version", 1}});
  ASSERT_TRUE(hello["ok"]) << hello.dump();
  EXPECT_EQ(hello["user"], "alice");
  EXPECT_EQ(hello["limits"]["max_message_bytes"], 2097152);  // runoutd's default (docs/server.md)

  json submit = client.request({{"type", "submit"}, {"idempotency_key", "k1"}, {"config", smallVoronoi(7)}});
  ASSERT_TRUE(submit["ok"]) << submit.dump();
  EXPECT_FALSE(submit["duplicate"]);
  const std::string id = submit["job"]["job_id"];
  // A retried submit with the same key makes no second job.
  json again = client.request({{"type", "submit"}, {"idempotency_key", "k1"}, {"config", smallVoronoi(7)}});
  ASSERT_TRUE(again["ok"]);
  EXPECT_TRUE(again["duplicate"]);
  EXPECT_EQ(again["job"]["job_id"], id);

  json watch = client.request({{"type", "watch"}, {"job_id", id}});
  ASSERT_TRUE(watch["ok"]) << watch.dump();
  std::uint64_t last_seq = watch["job"]["seq"];
  bool saw_running = watch["job"]["state"] == "RUNNING", saw_progress = false;
  json final_event;
  for (;;) {
    auto e = client.nextEvent(60s);
    ASSERT_TRUE(e.has_value()) << "no event";
    EXPECT_EQ((*e)["request_id"], watch["request_id"]);
    EXPECT_GT((*e)["seq"].get<std::uint64_t>(), last_seq);  // sequence numbers only grow
    last_seq = (*e)["seq"];
    if ((*e)["state"] == "RUNNING") saw_running = true;
    if ((*e)["kind"] == "progress") {
      saw_progress = true;
      EXPECT_GE((*e)["progress"]["fraction"].get<double>(), 0.0);
      EXPECT_LE((*e)["progress"]["fraction"].get<double>(), 1.0);
    }
    if ((*e)["state"] == "COMPLETED" || (*e)["state"] == "FAILED" || (*e)["state"] == "CANCELLED") {
      final_event = *e;
      break;
    }
  }
  EXPECT_TRUE(saw_running);
  EXPECT_TRUE(saw_progress);
  ASSERT_EQ(final_event["state"], "COMPLETED") << final_event.dump();
  EXPECT_EQ(final_event["kind"], "state");

  json status = client.request({{"type", "status"}, {"job_id", id}});
  ASSERT_TRUE(status["ok"]);
  EXPECT_EQ(status["job"]["state"], "COMPLETED");
  EXPECT_EQ(status["job"]["attempts"], 1);
  EXPECT_DOUBLE_EQ(status["job"]["progress"]["fraction"].get<double>(), 1.0);

  json result = client.request({{"type", "result"}, {"job_id", id}});
  ASSERT_TRUE(result["ok"]) << result.dump();
  EXPECT_EQ(result["summary"]["grain_model"], "voronoi");
  EXPECT_TRUE(result["summary"]["runout"].is_number());
  EXPECT_GT(result["summary"]["n_grains"].get<int>(), 0);
  std::map<std::string, std::uint64_t> files;
  for (const auto& f : result["files"]) files[f["name"]] = f["size_bytes"];
  for (const char* name : {"summary.json", "config.json", "grains.csv", "manifest.json"}) {
    EXPECT_TRUE(files.count(name)) << name;
  }
  // The manifest records provenance.
  const json manifest = json::parse(readFile(dir.path() + "/runs/" + id + "/manifest.json"));
  EXPECT_EQ(manifest["seed"], 7);
  EXPECT_FALSE(manifest["host"].get<std::string>().empty());
  EXPECT_TRUE(manifest["engine_version"].is_string());

  // Fetch grains.csv in small chunks; the bytes equal the file on disk.
  std::string fetched;
  std::uint64_t offset = 0;
  int chunks = 0;
  for (;;) {
    json r = client.request(
        {{"type", "fetch"}, {"job_id", id}, {"file", "grains.csv"}, {"offset", offset}, {"max_bytes", 1000}});
    ASSERT_TRUE(r["ok"]) << r.dump();
    ASSERT_TRUE(r.contains("__binary"));
    const std::string chunk = r["__binary"];
    EXPECT_EQ(chunk.size(), r["size_bytes"].get<std::uint64_t>());
    EXPECT_EQ(r["offset"], offset);
    EXPECT_EQ(r["total_bytes"], files["grains.csv"]);
    fetched += chunk;
    offset += chunk.size();
    ++chunks;
    if (r["eof"]) break;
    ASSERT_LT(chunks, 10000);
  }
  EXPECT_GT(chunks, 1);
  EXPECT_EQ(fetched, readFile(dir.path() + "/runs/" + id + "/grains.csv"));
  // At the end: an empty last chunk; past it: out_of_range.
  json at_end =
      client.request({{"type", "fetch"}, {"job_id", id}, {"file", "grains.csv"}, {"offset", offset}});
  EXPECT_TRUE(at_end["ok"]);
  EXPECT_EQ(at_end["size_bytes"], 0);
  EXPECT_TRUE(at_end["eof"]);
  json past =
      client.request({{"type", "fetch"}, {"job_id", id}, {"file", "grains.csv"}, {"offset", offset + 1}});
  EXPECT_EQ(past["error"]["code"], "out_of_range");
  json missing = client.request({{"type", "fetch"}, {"job_id", id}, {"file", "nothing.txt"}});
  EXPECT_EQ(missing["error"]["code"], "not_found");
  EXPECT_EQ(missing["error"]["path"], "/file");

  // The same config again (seed included) is served from the earlier result: COMPLETED at once.
  json cached = client.request({{"type", "submit"}, {"idempotency_key", "k2"}, {"config", smallVoronoi(7)}});
  ASSERT_TRUE(cached["ok"]);
  EXPECT_NE(cached["job"]["job_id"], id);
  EXPECT_EQ(cached["job"]["state"], "COMPLETED");
  EXPECT_EQ(cached["job"]["attempts"], 0);
  json cached_result = client.request({{"type", "result"}, {"job_id", cached["job"]["job_id"]}});
  ASSERT_TRUE(cached_result["ok"]);
  EXPECT_EQ(cached_result["summary"]["runout"], result["summary"]["runout"]);
}

TEST(RunoutdJobs, SweepOfSixConfigs) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "2"});
  zmq::context_t ctx;
  TestClient client(ctx, server.endpoint());
  json r = client.request({{"type", "sweep"},
                           {"idempotency_key", "sw1"},
                           {"base", tinySphere(1)},
                           {"grid", {{"mu_p", {0.2, 0.4, 0.6}}, {"seed", {1, 2}}}}});
  ASSERT_TRUE(r["ok"]) << r.dump();
  ASSERT_EQ(r["jobs"].size(), 6u);
  const std::string sweep_id = r["sweep_id"];
  std::vector<std::string> ids;
  for (const auto& j : r["jobs"]) ids.push_back(j["job_id"]);
  EXPECT_EQ(r["jobs"][1]["point"], json({{"mu_p", 0.2}, {"seed", 2}}));  // last axis fastest
  auto done = client.waitTerminal(ids, 60s);
  for (const auto& [id, e] : done) EXPECT_EQ(e["state"], "COMPLETED") << id << " " << e.dump();
  json list = client.request({{"type", "list"}, {"sweep_id", sweep_id}});
  ASSERT_TRUE(list["ok"]);
  EXPECT_EQ(list["jobs"].size(), 6u);
  for (const auto& j : list["jobs"]) EXPECT_EQ(j["sweep_id"], sweep_id);
  // Newest first, and paging with a cursor reads every job once.
  EXPECT_EQ(list["jobs"][0]["job_id"], ids.back());
  json page1 = client.request({{"type", "list"}, {"sweep_id", sweep_id}, {"limit", 4}});
  ASSERT_TRUE(page1["next_cursor"].is_string());
  json page2 = client.request(
      {{"type", "list"}, {"sweep_id", sweep_id}, {"limit", 4}, {"cursor", page1["next_cursor"]}});
  EXPECT_EQ(page1["jobs"].size() + page2["jobs"].size(), 6u);
  EXPECT_TRUE(page2["next_cursor"].is_null());
}

TEST(RunoutdJobs, CancelStopsARunningJobWithinASecond) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1", "--progress-interval-s", "0.2"});
  zmq::context_t ctx;
  TestClient client(ctx, server.endpoint());
  const std::string id = client.submit(longSphere(3), "long");
  const std::string queued = client.submit(tinySphere(4), "queued");
  ASSERT_TRUE(client.request({{"type", "watch"}, {"job_id", id}})["ok"]);
  // Running and reporting progress: its worker is connected and simulating.
  ASSERT_TRUE(client.waitEvent(
      id, [](const json& e) { return e["kind"] == "progress"; }, 30s));
  const auto t0 = Clock::now();
  json cancel = client.request({{"type", "cancel"}, {"job_id", id}});
  ASSERT_TRUE(cancel["ok"]) << cancel.dump();
  auto e = client.waitEvent(
      id, [](const json& ev) { return ev["state"] != "RUNNING"; }, 10s);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ((*e)["state"], "CANCELLED");
  EXPECT_LT(Clock::now() - t0, 1500ms);
  EXPECT_TRUE(server.workerPids().size() <= 1u);  // the next job may have started
  // A repeated cancel is harmless; the queued job still runs.
  EXPECT_EQ(client.request({{"type", "cancel"}, {"job_id", id}})["jobs"][0]["state"], "CANCELLED");
  auto done = client.waitTerminal({queued}, 30s);
  EXPECT_EQ(done[queued]["state"], "COMPLETED");
  // Cancelling a COMPLETED job is a conflict.
  EXPECT_EQ(client.request({{"type", "cancel"}, {"job_id", queued}})["error"]["code"], "conflict");
}

TEST(RunoutdJobs, CancelPendingJobAndSweep) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0"});  // queue only: everything stays PENDING
  zmq::context_t ctx;
  TestClient client(ctx, server.endpoint());
  const std::string id = client.submit(tinySphere(1), "p1");
  ASSERT_TRUE(client.request({{"type", "watch"}, {"job_id", id}})["ok"]);
  json c = client.request({{"type", "cancel"}, {"job_id", id}});
  EXPECT_EQ(c["jobs"][0]["state"], "CANCELLED");
  auto e = client.nextEvent(5s);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ((*e)["state"], "CANCELLED");
  json sweep = client.request({{"type", "sweep"},
                               {"idempotency_key", "s"},
                               {"base", tinySphere(1)},
                               {"grid", {{"seed", {5, 6, 7}}}}});
  ASSERT_TRUE(sweep["ok"]);
  json sc = client.request({{"type", "cancel"}, {"sweep_id", sweep["sweep_id"]}});
  ASSERT_TRUE(sc["ok"]) << sc.dump();
  ASSERT_EQ(sc["jobs"].size(), 3u);
  for (const auto& j : sc["jobs"]) EXPECT_EQ(j["state"], "CANCELLED");
}

TEST(RunoutdJobs, HundredSmallSubmissionsAllComplete) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "2"});
  zmq::context_t ctx;
  TestClient client(ctx, server.endpoint());
  std::vector<std::string> ids;
  for (int i = 0; i < 100; ++i) ids.push_back(client.submit(tinySphere(1000 + i, 0.005), numbered("h", i)));
  EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), 100u);
  // 6 s on a quiet 2-core VM; 120 s ran out when starved at nice 5 beside two benchmark runs.
  auto done = client.waitTerminal(ids, 240s);
  ASSERT_EQ(done.size(), 100u);
  for (const auto& [id, e] : done) EXPECT_EQ(e["state"], "COMPLETED") << id << " " << e.dump();
  EXPECT_EQ(client.missedEvents(), 0);  // every terminal state came as an event
  json list = client.request({{"type", "list"}, {"states", {"COMPLETED"}}, {"limit", 1000}});
  EXPECT_EQ(list["jobs"].size(), 100u);
}

TEST(RunoutdJobs, UsersSeeOnlyTheirOwnJobs) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1"});
  zmq::context_t ctx;
  TestClient alice(ctx, server.endpoint(), "alice");
  TestClient bob(ctx, server.endpoint(), "bob");
  const std::string id = alice.submit(tinySphere(9), "a1");
  alice.waitTerminal({id}, 30s);
  for (const char* type : {"status", "watch", "cancel", "result"}) {
    json r = bob.request({{"type", type}, {"job_id", id}});
    EXPECT_FALSE(r["ok"]) << type;
    EXPECT_EQ(r["error"]["code"], "not_found") << type << " " << r.dump();
    EXPECT_EQ(r["error"]["path"], "/job_id") << type;
  }
  json fetch = bob.request({{"type", "fetch"}, {"job_id", id}, {"file", "summary.json"}});
  EXPECT_EQ(fetch["error"]["code"], "not_found");
  EXPECT_EQ(bob.request({{"type", "list"}})["jobs"].size(), 0u);
  EXPECT_EQ(alice.request({{"type", "list"}})["jobs"].size(), 1u);
  json other = bob.request({{"type", "list"}, {"owner", "alice"}});
  EXPECT_EQ(other["error"]["code"], "forbidden");
  // The job is untouched by bob's cancel.
  EXPECT_EQ(alice.request({{"type", "status"}, {"job_id", id}})["job"]["state"], "COMPLETED");
}

}  // namespace
}  // namespace runout::testing
