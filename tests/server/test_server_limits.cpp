// Resource bounds, quotas and fair share of a real runoutd (docs/server.md, "Limits" and "Quotas and
// fair share"): what a hostile or careless client can make the server hold, measured as the server's
// VmRSS (/proc/PID/status), and whether another client is still served quickly meanwhile (the median of
// several pings: one ping on a loaded 2-core CI machine can take a scheduler slice or two, the median
// shows the server, not the machine). Loopback only; every loop is bounded.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "test_server_harness.h"

namespace runout::testing {
namespace {

constexpr std::int64_t kRssBoundKb = 200 * 1024;  // 200 MB: the bound the issue asks for
constexpr double kPingBoundMs = 50.0;

/// A field of /proc/PID/status in kB (VmRSS, VmHWM); -1 when absent.
std::int64_t procStatusKb(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::stoll(line.substr(field.size() + 1));
  }
  return -1;
}

/// The median round trip of `n` pings [ms].
double medianPingMs(TestClient& c, int n = 7) {
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    json r = c.request({{"type", "ping"}}, 20s);
    EXPECT_TRUE(r.value("ok", false)) << r.dump();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

/// Sends frames zero-copy from caller-owned buffers (the test must not hold 768 MB itself).
void sendZeroCopy(zmq::socket_t& s, const std::vector<const std::string*>& frames) {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    zmq::message_t m(const_cast<char*>(frames[i]->data()), frames[i]->size(), nullptr);
    s.send(m, i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  }
}

std::string envelopeBody(const json& body) { return proto::encodeEnvelope(body)[1]; }

TEST(RunoutdLimits, MultipartMessagesAreBoundedOverAllFrames) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0"});
  zmq::context_t ctx(1);
  TestClient other(ctx, server.endpoint(), "bob");
  EXPECT_TRUE(other.request({{"type", "ping"}}).value("ok", false));

  // 96 frames of 8 MiB: each frame is over the per-frame cap (ZMQ_MAXMSGSIZE = limit + 64 KiB), so
  // libzmq drops the connection at the first frame header, before allocating it.
  const std::string sig = "RUNOUT01";
  const std::string body = envelopeBody({{"type", "ping"}, {"request_id", "big"}, {"user", "mallory"}});
  const std::string big(8u << 20, 'x');
  {
    zmq::socket_t hostile(ctx, zmq::socket_type::dealer);
    hostile.set(zmq::sockopt::linger, 0);
    hostile.connect(server.endpoint());
    std::vector<const std::string*> frames = {&sig, &body};
    for (int i = 0; i < 94; ++i) frames.push_back(&big);
    sendZeroCopy(hostile, frames);
    std::int64_t peak_during = 0;
    for (int i = 0; i < 20; ++i) {  // 2 s of sampling while it is sent
      peak_during = std::max(peak_during, procStatusKb(server.pid(), "VmRSS"));
      std::this_thread::sleep_for(100ms);
    }
    EXPECT_LT(peak_during, kRssBoundKb) << "VmRSS while receiving 96 x 8 MiB";
  }
  // Within the frame cap but over the message limit (2 MiB by default): 8 frames of 1 MiB are counted
  // together and refused with limit_exceeded, the frames past the limit dropped as they are read.
  {
    TestClient sender(ctx, server.endpoint(), "mallory");
    const std::string mib(1u << 20, 'y');
    std::vector<std::string> frames = {sig, body};
    for (int i = 0; i < 8; ++i) frames.push_back(mib);
    sender.sendFrames(frames);
    auto reply = sender.recvReplyFrames(20s);
    ASSERT_TRUE(reply.has_value());
    json r = json::parse((*reply)[1]);
    EXPECT_EQ(r["error"]["code"], "limit_exceeded") << r.dump();
    EXPECT_EQ(r["request_id"], "big");
    EXPECT_NE(r["error"]["message"].get<std::string>().find("all frames"), std::string::npos);
  }
  const std::int64_t rss = procStatusKb(server.pid(), "VmRSS");
  const std::int64_t hwm = procStatusKb(server.pid(), "VmHWM");
  std::fprintf(stderr, "multipart: server VmRSS %lld kB, VmHWM %lld kB\n", (long long)rss, (long long)hwm);
  EXPECT_LT(rss, kRssBoundKb);
  EXPECT_LT(hwm, kRssBoundKb);
  const double ping = medianPingMs(other);
  std::fprintf(stderr, "multipart: another client's median ping %.2f ms\n", ping);
  EXPECT_LT(ping, kPingBoundMs);
}

TEST(RunoutdLimits, UnreadFetchesStayWithinTheReplyCredit) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1"});
  zmq::context_t ctx(1);
  TestClient alice(ctx, server.endpoint(), "alice");
  const std::string id = alice.submit(tinySphere(11), "k1");
  auto done = alice.waitTerminal({id}, 120s);
  ASSERT_EQ(done[id]["state"], "COMPLETED") << done[id].dump();
  // A result file of 6 MiB: the worker's log, which the server wrote, grown by the test.
  {
    std::ofstream log(dir.path() + "/runs/" + id + "/worker.log", std::ios::app | std::ios::binary);
    log << std::string(6u << 20, 'z');
  }
  // A reader that never reads: one message in its receive queue and a small kernel buffer, so what the
  // server sends stays queued on the server's side.
  zmq::socket_t lazy(ctx, zmq::socket_type::dealer);
  lazy.set(zmq::sockopt::linger, 0);
  lazy.set(zmq::sockopt::rcvhwm, 1);
  lazy.set(zmq::sockopt::rcvbuf, 4096);
  lazy.connect(server.endpoint());
  for (int i = 0; i < 300; ++i) {
    const proto::Frames frames = proto::encodeEnvelope({{"type", "fetch"},
                                                        {"request_id", numbered("f", i)},
                                                        {"user", "alice"},
                                                        {"job_id", id},
                                                        {"file", "worker.log"},
                                                        {"max_bytes", 4u << 20}});
    lazy.send(zmq::buffer(frames[0]), zmq::send_flags::sndmore);
    lazy.send(zmq::buffer(frames[1]), zmq::send_flags::none);
  }
  std::this_thread::sleep_for(2s);  // the server has answered all 300 by now
  const std::int64_t rss = procStatusKb(server.pid(), "VmRSS");
  const std::int64_t hwm = procStatusKb(server.pid(), "VmHWM");
  std::fprintf(stderr, "300 unread fetches: server VmRSS %lld kB, VmHWM %lld kB\n", (long long)rss,
               (long long)hwm);
  EXPECT_LT(rss, kRssBoundKb);
  EXPECT_LT(hwm, kRssBoundKb);
  const double ping = medianPingMs(alice);
  std::fprintf(stderr, "300 unread fetches: another client's median ping %.2f ms\n", ping);
  EXPECT_LT(ping, kPingBoundMs);

  // Now read: a few chunks came (the credit, 16 MiB, is 4 chunks of 4 MiB), the rest were refused
  // `unavailable` without being read from disk.
  int chunks = 0, refused = 0;
  for (int i = 0; i < 300; ++i) {
    zmq::pollitem_t item{lazy.handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, 10s);
    ASSERT_TRUE(item.revents & ZMQ_POLLIN) << "reply " << i << " missing";
    std::vector<zmq::message_t> parts;
    ASSERT_TRUE(zmq::recv_multipart(lazy, std::back_inserter(parts)));
    json r = json::parse(parts[1].to_string());
    if (r.value("ok", false)) {
      ++chunks;
      EXPECT_EQ(parts.size(), 3u);
    } else {
      ++refused;
      EXPECT_EQ(r["error"]["code"], "unavailable") << r.dump();
    }
  }
  std::fprintf(stderr, "300 unread fetches: %d chunks sent, %d refused\n", chunks, refused);
  EXPECT_GE(chunks, 1);
  EXPECT_LE(chunks, 12);  // the credit plus what the kernel buffers took while it was being read
  // Read, the credit is back: the next fetch is served.
  json again =
      alice.request({{"type", "fetch"}, {"job_id", id}, {"file", "worker.log"}, {"max_bytes", 4u << 20}});
  EXPECT_TRUE(again.value("ok", false)) << again.dump().substr(0, 300);
}

TEST(RunoutdLimits, FortyThousandDeadWatchersCostLittle) {
  TempDir dir;
  // Limits raised so that all 40,000 watches are taken, as in the probe; the defaults are
  // checked in WatchLimitsAreEnforced.
  ServerProcess server(dir.path(), {"--jobs", "0", "--max-watchers", "40000", "--max-watchers-per-user",
                                    "1000", "--max-watchers-per-job", "1000"});
  zmq::context_t ctx(1);
  TestClient other(ctx, server.endpoint(), "bob");
  constexpr int kUsers = 40, kPerUser = 1000;
  std::vector<std::string> jobs;
  std::vector<std::unique_ptr<TestClient>> watchers;
  for (int u = 0; u < kUsers; ++u) {
    watchers.push_back(std::make_unique<TestClient>(ctx, server.endpoint(), numbered("w", u)));
    jobs.push_back(watchers.back()->submit(tinySphere(static_cast<std::uint64_t>(u)), "k"));
  }
  int accepted = 0;
  for (int u = 0; u < kUsers; ++u) {
    for (int i = 0; i < kPerUser; ++i) {
      watchers[u]->sendFrames(proto::encodeEnvelope({{"type", "watch"},
                                                     {"request_id", numbered("w", i)},
                                                     {"user", numbered("w", u)},
                                                     {"job_id", jobs[u]}}));
    }
    for (int i = 0; i < kPerUser; ++i) {
      auto f = watchers[u]->recvReplyFrames(20s);
      ASSERT_TRUE(f.has_value());
      accepted += json::parse((*f)[1]).value("ok", false) ? 1 : 0;
    }
  }
  EXPECT_EQ(accepted, kUsers * kPerUser);
  const double ping_live = medianPingMs(other);
  watchers.clear();  // 40,000 dead watchers: their connections close
  std::this_thread::sleep_for(500ms);
  // Each cancel is a state event to 1,000 dead watchers: the first send finds the peer gone and all its
  // watches go at once, each removal O(1).
  const auto t0 = Clock::now();
  for (int u = 0; u < kUsers; ++u) {
    TestClient owner(ctx, server.endpoint(), numbered("w", u));
    json r = owner.request({{"type", "cancel"}, {"job_id", jobs[u]}}, 20s);
    EXPECT_TRUE(r.value("ok", false)) << r.dump();
  }
  const double cancel_s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double ping = medianPingMs(other);
  const std::int64_t rss = procStatusKb(server.pid(), "VmRSS");
  std::fprintf(
      stderr,
      "40,000 watchers: median ping %.2f ms while live, %.2f ms after; 40 cancels %.2f s; VmRSS %lld kB\n",
      ping_live, ping, cancel_s, (long long)rss);
  EXPECT_LT(ping_live, kPingBoundMs);
  EXPECT_LT(ping, kPingBoundMs);
  EXPECT_LT(rss, kRssBoundKb);
}

TEST(RunoutdLimits, WatchLimitsAreEnforced) {
  TempDir dir;
  ServerProcess server(dir.path(),
                       {"--jobs", "0", "--max-watchers-per-job", "3", "--max-watchers-per-user", "5"});
  zmq::context_t ctx(1);
  TestClient alice(ctx, server.endpoint(), "alice");
  const std::string a = alice.submit(tinySphere(1), "a");
  const std::string b = alice.submit(tinySphere(2), "b");
  EXPECT_TRUE(alice.request({{"type", "watch"}, {"job_id", a}, {"request_id", "wa"}}).value("ok", false));
  for (int i = 0; i < 2; ++i)
    EXPECT_TRUE(alice.request({{"type", "watch"}, {"job_id", a}}).value("ok", false));
  json over = alice.request({{"type", "watch"}, {"job_id", a}});
  EXPECT_EQ(over["error"]["code"], "limit_exceeded") << over.dump();
  EXPECT_EQ(over["error"]["path"], "/job_id");
  EXPECT_NE(over["error"]["message"].get<std::string>().find("--max-watchers-per-job"), std::string::npos);
  for (int i = 0; i < 2; ++i)
    EXPECT_TRUE(alice.request({{"type", "watch"}, {"job_id", b}}).value("ok", false));
  over = alice.request({{"type", "watch"}, {"job_id", b}});
  EXPECT_NE(over["error"]["message"].get<std::string>().find("--max-watchers-per-user"), std::string::npos)
      << over.dump();
  // A retried watch (same request_id, same connection) is the same watch, not a new one.
  json retry = alice.request({{"type", "watch"}, {"job_id", a}, {"request_id", "wa"}});
  EXPECT_TRUE(retry.value("ok", false)) << retry.dump();
  // Cancelling ends a's watches (terminal state): their slots are free again.
  EXPECT_TRUE(alice.request({{"type", "cancel"}, {"job_id", a}}).value("ok", false));
  EXPECT_TRUE(alice.request({{"type", "watch"}, {"job_id", b}}).value("ok", false));
}

TEST(RunoutdLimits, ConnectionsAreBoundedWithAClearError) {
  // 2,000 client sockets need about 4,000 descriptors here and 2,000 in runoutd (which inherits ours).
  rlimit fds{};
  ::getrlimit(RLIMIT_NOFILE, &fds);
  if (fds.rlim_max < 6000) GTEST_SKIP() << "RLIMIT_NOFILE hard limit " << fds.rlim_max << " < 6000";
  fds.rlim_cur = std::max<rlim_t>(fds.rlim_cur, 6000);
  ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &fds), 0);
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0", "--max-clients", "1000"});
  zmq::context_t ctx(1);
  ctx.set(zmq::ctxopt::max_sockets, 4096);
  TestClient other(ctx, server.endpoint(), "bob");
  EXPECT_TRUE(other.request({{"type", "ping"}}).value("ok", false));  // bob holds one of the 1000
  constexpr int kConnections = 2000;
  std::vector<std::unique_ptr<zmq::socket_t>> sockets;
  for (int i = 0; i < kConnections; ++i) {
    auto s = std::make_unique<zmq::socket_t>(ctx, zmq::socket_type::dealer);
    s->set(zmq::sockopt::linger, 0);
    s->connect(server.endpoint());
    const proto::Frames f = proto::encodeEnvelope({{"type", "ping"}, {"request_id", "p"}, {"user", "crowd"}});
    s->send(zmq::buffer(f[0]), zmq::send_flags::sndmore);
    s->send(zmq::buffer(f[1]), zmq::send_flags::none);
    sockets.push_back(std::move(s));
  }
  int served = 0, refused = 0;
  std::string message;
  for (auto& s : sockets) {
    zmq::pollitem_t item{s->handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, 30s);
    ASSERT_TRUE(item.revents & ZMQ_POLLIN);
    std::vector<zmq::message_t> parts;
    ASSERT_TRUE(zmq::recv_multipart(*s, std::back_inserter(parts)));
    json r = json::parse(parts[1].to_string());
    if (r.value("ok", false)) {
      ++served;
    } else {
      ++refused;
      EXPECT_EQ(r["error"]["code"], "unavailable");
      message = r["error"]["message"];
    }
  }
  const double ping = medianPingMs(other);
  const std::int64_t rss = procStatusKb(server.pid(), "VmRSS");
  std::fprintf(stderr, "2,000 connections: %d served, %d refused; median ping %.2f ms; VmRSS %lld kB\n",
               served, refused, ping, (long long)rss);
  EXPECT_EQ(served, 999);
  EXPECT_EQ(refused, kConnections - 999);
  EXPECT_NE(message.find("--max-clients"), std::string::npos) << message;
  EXPECT_LT(ping, kPingBoundMs);
  EXPECT_LT(rss, kRssBoundKb);
}

TEST(RunoutdLimits, IdleConnectionsAreForgotten) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0", "--max-clients", "2", "--client-idle-s", "1"});
  zmq::context_t ctx(1);
  TestClient a(ctx, server.endpoint()), b(ctx, server.endpoint()), c(ctx, server.endpoint());
  EXPECT_TRUE(a.request({{"type", "ping"}}).value("ok", false));
  EXPECT_TRUE(b.request({{"type", "ping"}}).value("ok", false));
  json refused = c.request({{"type", "ping"}});
  EXPECT_EQ(refused["error"]["code"], "unavailable") << refused.dump();
  std::this_thread::sleep_for(2500ms);  // a and b idle past 1 s: forgotten
  EXPECT_TRUE(c.request({{"type", "ping"}}).value("ok", false));
}

TEST(RunoutdQuotas, OverQuotaSubmitsGetQuotaExceeded) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0", "--quota-queued-jobs", "3", "--admin", "boss"});
  zmq::context_t ctx(1);
  TestClient alice(ctx, server.endpoint(), "alice");
  for (int i = 0; i < 3; ++i) alice.submit(tinySphere(static_cast<std::uint64_t>(i)), numbered("k", i));
  json over = alice.request({{"type", "submit"}, {"idempotency_key", "k9"}, {"config", tinySphere(9)}});
  EXPECT_EQ(over["error"]["code"], "quota_exceeded") << over.dump();
  EXPECT_NE(over["error"]["message"].get<std::string>().find("--quota-queued-jobs"), std::string::npos);
  // A retried submit of a job that exists is not a new job: never refused by the quota.
  json retry = alice.request({{"type", "submit"}, {"idempotency_key", "k0"}, {"config", tinySphere(0)}});
  EXPECT_TRUE(retry.value("ok", false)) << retry.dump();
  EXPECT_TRUE(retry["duplicate"].get<bool>());
  // A sweep counts all its points.
  json sweep = alice.request(
      {{"type", "sweep"}, {"idempotency_key", "s"}, {"base", tinySphere(1)}, {"grid", {{"seed", {20, 21}}}}});
  EXPECT_EQ(sweep["error"]["code"], "quota_exceeded") << sweep.dump();
  // Another user has a quota of her own; an admin has none.
  TestClient bob(ctx, server.endpoint(), "bob");
  bob.submit(tinySphere(1), "b");
  TestClient boss(ctx, server.endpoint(), "boss");
  for (int i = 0; i < 5; ++i) boss.submit(tinySphere(static_cast<std::uint64_t>(i)), numbered("k", i));
  // A cancelled job frees its place in the queue.
  json jobs = alice.request({{"type", "list"}})["jobs"];
  EXPECT_TRUE(alice.request({{"type", "cancel"}, {"job_id", jobs[0]["job_id"]}}).value("ok", false));
  EXPECT_TRUE(alice.request({{"type", "submit"}, {"idempotency_key", "k9"}, {"config", tinySphere(9)}})
                  .value("ok", false));
}

TEST(RunoutdQuotas, CoreHoursAndRunningJobs) {
  TempDir dir;
  // 1e-6 core-hours = 3.6 ms: one tiny job uses it up. Two slots, one running job per user.
  ServerProcess server(dir.path(),
                       {"--jobs", "2", "--quota-core-hours", "1e-6", "--quota-running-jobs", "1"});
  zmq::context_t ctx(1);
  TestClient alice(ctx, server.endpoint(), "alice");
  // One sweep, so the core-hour check happens once, before either job ran.
  json sw = alice.request(
      {{"type", "sweep"}, {"idempotency_key", "s"}, {"base", tinySphere(1)}, {"grid", {{"seed", {1, 2}}}}});
  ASSERT_TRUE(sw.value("ok", false)) << sw.dump();
  const std::string first = sw["jobs"][0]["job_id"];
  const std::string second = sw["jobs"][1]["job_id"];
  EXPECT_TRUE(alice.request({{"type", "watch"}, {"job_id", first}}).value("ok", false));
  EXPECT_TRUE(alice.request({{"type", "watch"}, {"job_id", second}}).value("ok", false));
  // The running quota: the second job starts only after the first ended, although a slot was free.
  std::vector<std::pair<std::string, std::string>> order;  // (job, state) as the events came
  const auto deadline = Clock::now() + 120s;
  int terminal = 0;
  while (terminal < 2 && Clock::now() < deadline) {
    auto e = alice.nextEvent(5s);
    if (!e || (*e)["kind"] != "state") continue;
    order.emplace_back((*e)["job_id"], (*e)["state"]);
    if ((*e)["state"] != "RUNNING") ++terminal;
  }
  ASSERT_EQ(terminal, 2);
  const auto pos = [&](const std::string& job, const std::string& state) {
    return std::find(order.begin(), order.end(), std::make_pair(job, state)) - order.begin();
  };
  EXPECT_LT(pos(first, "COMPLETED"), pos(second, "RUNNING"));
  json over = alice.request({{"type", "submit"}, {"idempotency_key", "a3"}, {"config", tinySphere(3)}});
  EXPECT_EQ(over["error"]["code"], "quota_exceeded") << over.dump();
  EXPECT_NE(over["error"]["message"].get<std::string>().find("--quota-core-hours"), std::string::npos);
}

TEST(RunoutdQuotas, AnotherUsersJobStartsWithinOneSlotTurnover) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1", "--quota-queued-jobs", "5000"});
  zmq::context_t ctx(1);
  TestClient hog(ctx, server.endpoint(), "hog");
  // 2,000 queued jobs in two sweeps (two transactions rather than 2,000 fsyncs).
  for (int s = 0; s < 2; ++s) {
    json seeds = json::array();
    for (int i = 0; i < 1000; ++i) seeds.push_back(1000 * s + i + 1);
    json r = hog.request({{"type", "sweep"},
                          {"idempotency_key", numbered("s", s)},
                          {"base", tinySphere(0)},
                          {"grid", {{"seed", seeds}}}},
                         60s);
    ASSERT_TRUE(r.value("ok", false)) << r.dump().substr(0, 400);
  }
  auto started = [&] {
    json r = hog.request({{"type", "list"}, {"states", {"RUNNING", "COMPLETED", "FAILED"}}, {"limit", 1000}});
    return r["jobs"].size();
  };
  std::this_thread::sleep_for(500ms);
  TestClient bob(ctx, server.endpoint(), "bob");
  const std::size_t before = started();
  const std::string id = bob.submit(tinySphere(7), "b");
  EXPECT_TRUE(bob.request({{"type", "watch"}, {"job_id", id}}).value("ok", false));
  auto running = bob.waitEvent(
      id, [](const json& e) { return e["state"] != "PENDING"; }, 120s);
  ASSERT_TRUE(running.has_value());
  const std::size_t after = started();
  std::fprintf(stderr, "fairness: hog had %zu jobs started at bob's submit, %zu when bob's started\n", before,
               after);
  // One slot: the hog job running at bob's submit ends, then bob's starts; at most one more hog job
  // may have started in the instant between the list and the submit.
  EXPECT_LE(after, before + 1);
  EXPECT_TRUE(hog.request({{"type", "cancel"}, {"sweep_id", "s-00000001"}}, 60s).value("ok", false));
}

TEST(RunoutdQuotas, ListPagesFollowCursorsNewestFirst) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0"});
  zmq::context_t ctx(1);
  TestClient alice(ctx, server.endpoint(), "alice");
  json seeds = json::array();
  for (int i = 0; i < 250; ++i) seeds.push_back(i + 1);
  ASSERT_TRUE(alice
                  .request({{"type", "sweep"},
                            {"idempotency_key", "s"},
                            {"base", tinySphere(0)},
                            {"grid", {{"seed", seeds}}}})
                  .value("ok", false));
  std::vector<std::string> ids;
  json cursor = nullptr;
  int pages = 0;
  do {
    json req = {{"type", "list"}, {"limit", 100}};
    if (!cursor.is_null()) req["cursor"] = cursor;
    json r = alice.request(req);
    ASSERT_TRUE(r.value("ok", false)) << r.dump();
    for (const auto& j : r["jobs"]) ids.push_back(j["job_id"]);
    cursor = r["next_cursor"];
    ++pages;
    if (pages == 1) alice.submit(tinySphere(999), "late");  // a new job does not shift later pages
  } while (!cursor.is_null() && pages < 10);
  EXPECT_EQ(pages, 3);
  ASSERT_EQ(ids.size(), 250u);
  EXPECT_TRUE(std::is_sorted(ids.rbegin(), ids.rend()));
  EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), 250u);
  json bad = alice.request({{"type", "list"}, {"cursor", "o12"}});
  EXPECT_EQ(bad["error"]["code"], "invalid_argument");
  EXPECT_EQ(bad["error"]["path"], "/cursor");
}

TEST(RunoutdLimits, WorkerWallTimeAndOutputsAreBounded) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1", "--max-job-wall-s", "0.01"});
  zmq::context_t ctx(1);
  TestClient alice(ctx, server.endpoint(), "alice");
  const std::string id = alice.submit(tinySphere(5), "w");
  auto done = alice.waitTerminal({id}, 60s);
  EXPECT_EQ(done[id]["state"], "FAILED");
  const std::string error = done[id].value("error", "");
  EXPECT_NE(error.find("wall-time limit"), std::string::npos) << done[id].dump();
  // Outputs: 10^7 grains x 1000 snapshots is refused at submit, naming the field.
  json times = json::array();
  for (int i = 0; i < 1000; ++i) times.push_back(0.001 * (i + 1));
  // About 3.6e6 spheres (within max_grains 1e7) x 1001 snapshots.
  json huge = {{"grain_model", "sphere"}, {"d_m", 0.002},   {"R_i_over_d", 100},        {"alpha", 1},
               {"max_grains", 1e7},       {"t_max_s", 1.0}, {"snapshot_times_s", times}};
  json r = alice.request({{"type", "submit"}, {"idempotency_key", "huge"}, {"config", huge}});
  EXPECT_EQ(r["error"]["code"], "limit_exceeded") << r.dump().substr(0, 400);
  EXPECT_EQ(r["error"]["path"], "/config/snapshot_times_s") << r.dump().substr(0, 400);
}

}  // namespace
}  // namespace runout::testing
