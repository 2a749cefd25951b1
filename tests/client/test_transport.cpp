// The client's transport (Lazy Pirate retries, stale replies) and watch loop (snapshot, repeats, gaps,
// quiet streams) against an in-process fake server: a ROUTER on tcp://127.0.0.1:* (the bound port read
// back, no sleeps) whose replies each test scripts.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "client/commands.h"
#include "client/transport.h"

namespace runout::client {
namespace {

using proto::Frames;
using proto::Reply;

/// A ROUTER in a thread. For the n-th request (from 0) the script returns the replies to send (none, to
/// simulate a lost request or reply).
class FakeServer {
 public:
  using Script = std::function<std::vector<Reply>(const proto::Request&, int n)>;

  explicit FakeServer(Script script)
      : script_(std::move(script)), socket_(context_, zmq::socket_type::router) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.bind("tcp://127.0.0.1:*");
    endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] { loop(); });
  }
  ~FakeServer() {
    stop_ = true;
    thread_.join();
  }

  const std::string& endpoint() const { return endpoint_; }
  std::vector<proto::Request> requests() {
    std::lock_guard<std::mutex> lock(mutex_);
    return requests_;
  }

 private:
  void loop() {
    while (!stop_) {
      zmq::pollitem_t item{socket_.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, std::chrono::milliseconds(20)) <= 0) continue;
      std::vector<zmq::message_t> msgs;
      if (!zmq::recv_multipart(socket_, std::back_inserter(msgs))) continue;
      Frames frames;
      for (std::size_t i = 1; i < msgs.size(); ++i) frames.push_back(msgs[i].to_string());
      Result<proto::Request> req = proto::decodeRequestFrames(frames);
      ASSERT_TRUE(req) << req.error().describe();
      int n = 0;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        n = static_cast<int>(requests_.size());
        requests_.push_back(*req);
      }
      for (const Reply& reply : script_(*req, n)) {
        std::vector<zmq::const_buffer> parts{zmq::buffer(msgs[0].data(), msgs[0].size())};
        const Frames out = proto::encodeReplyFrames(reply);
        for (const std::string& f : out) parts.emplace_back(f.data(), f.size());
        zmq::send_multipart(socket_, parts);
      }
    }
  }

  Script script_;
  zmq::context_t context_;
  zmq::socket_t socket_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<proto::Request> requests_;
  std::thread thread_;
};

GlobalOptions options(const std::string& endpoint, std::int64_t timeout_ms = 300, int retries = 2) {
  GlobalOptions o;
  o.server = endpoint;
  o.user = "alice";
  o.timeout_ms = timeout_ms;
  o.retries = retries;
  o.quiet = true;
  return o;
}

proto::JobStatus job(proto::JobState state, std::uint64_t seq, double fraction = 0) {
  proto::JobStatus j;
  j.job_id = "j-1";
  j.user = "alice";
  j.state = state;
  j.seq = seq;
  j.created_at_ms = 1797180235123;
  j.progress.fraction = fraction;
  return j;
}

Reply event(const std::string& rid, proto::JobState state, std::uint64_t seq) {
  proto::ProgressEvent e;
  e.job_id = "j-1";
  e.seq = seq;
  e.at_ms = 1797180236000;
  e.kind = proto::EventKind::kState;
  e.state = state;
  if (state == proto::JobState::kFailed) e.error = "numerical: grain 3";
  return Reply{rid, e};
}

Reply pong(const std::string& rid) { return Reply{rid, proto::PingReply{1797180236000}}; }

TEST(Transport, RetriesALostRequestWithTheSameRequestId) {
  FakeServer server([](const proto::Request& r, int n) {
    if (n == 0) return std::vector<Reply>{};  // lost
    return std::vector<Reply>{pong(r.request_id)};
  });
  Connection c(options(server.endpoint(), 200, 2));
  const proto::Request req = c.makeRequest(proto::PingRequest{});
  Result<Received> got = c.call(req);
  ASSERT_TRUE(got) << got.error().describe();
  EXPECT_TRUE(got->reply.ok());
  EXPECT_EQ(got->body["type"], "ping");
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].request_id, req.request_id);
  EXPECT_EQ(seen[1].request_id, req.request_id);
  EXPECT_EQ(seen[1].user, "alice");
}

TEST(Transport, GivesUpAfterOnePlusRetriesAttempts) {
  FakeServer server([](const proto::Request&, int) { return std::vector<Reply>{}; });
  Connection c(options(server.endpoint(), 100, 2));
  const auto t0 = std::chrono::steady_clock::now();
  Result<Received> got = c.call(c.makeRequest(proto::PingRequest{}));
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  ASSERT_FALSE(got);
  EXPECT_EQ(got.error().code, ErrorCode::kUnavailable);
  EXPECT_EQ(transportFailure(got.error()).exit, ExitCode::kUnreachable);
  EXPECT_EQ(server.requests().size(), 3u);
  EXPECT_GE(elapsed, std::chrono::milliseconds(250));  // 3 x 100 ms, less poll rounding
  EXPECT_LT(elapsed, std::chrono::milliseconds(3000));
}

TEST(Transport, DropsRepliesToOtherRequests) {
  FakeServer server([](const proto::Request& r, int) {
    return std::vector<Reply>{pong("someone-else"), pong(r.request_id)};
  });
  Connection c(options(server.endpoint()));
  Result<Received> got = c.call(c.makeRequest(proto::PingRequest{}));
  ASSERT_TRUE(got) << got.error().describe();
  EXPECT_NE(got->reply.request_id, "someone-else");
  EXPECT_EQ(server.requests().size(), 1u);
}

TEST(Transport, ServerErrorIsAReplyNotATransportFailure) {
  FakeServer server([](const proto::Request& r, int) {
    Error e;
    e.code = ErrorCode::kForbidden;
    e.message = "job j-1 belongs to another user";
    e.path = "/job_id";
    return std::vector<Reply>{proto::errorReply(r.request_id, e)};
  });
  const GlobalOptions o = options(server.endpoint());
  EXPECT_EQ(cmdStatus(o, "j-1"), toInt(ExitCode::kNotFound));
}

TEST(Submit, RetryResendsTheSameIdempotencyKey) {
  const std::string cfg = ::testing::TempDir() + "/client_submit_cfg.json";
  std::ofstream(cfg) << R"({"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1})";
  FakeServer server([](const proto::Request& r, int n) {
    if (n == 0) return std::vector<Reply>{};  // the reply is lost: the client must retry
    return std::vector<Reply>{
        Reply{r.request_id, proto::SubmitReply{job(proto::JobState::kPending, 1), false}}};
  });
  SubmitArgs args;
  args.configs = {cfg};
  EXPECT_EQ(cmdSubmit(options(server.endpoint(), 200, 2), args), 0);
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 2u);
  const auto& a = std::get<proto::SubmitRequest>(seen[0].body);
  const auto& b = std::get<proto::SubmitRequest>(seen[1].body);
  EXPECT_FALSE(a.idempotency_key.empty());
  EXPECT_EQ(a.idempotency_key, b.idempotency_key);
  EXPECT_EQ(seen[0].request_id, seen[1].request_id);
}

TEST(Submit, InvalidConfigIsRejectedLocally) {
  const std::string cfg = ::testing::TempDir() + "/client_submit_bad.json";
  std::ofstream(cfg)
      << R"({"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1, "mu_p": 3})";
  FakeServer server([](const proto::Request&, int) { return std::vector<Reply>{}; });
  SubmitArgs args;
  args.configs = {cfg};
  EXPECT_EQ(cmdSubmit(options(server.endpoint()), args), toInt(ExitCode::kInvalidConfig));
  EXPECT_TRUE(server.requests().empty());
}

TEST(Watch, GapThenTerminalEvent) {
  std::string watch_rid;
  std::mutex m;
  FakeServer server([&](const proto::Request& r, int) {
    if (r.type() == proto::RequestType::kWatch) {
      {
        std::lock_guard<std::mutex> lock(m);
        watch_rid = r.request_id;
      }
      return std::vector<Reply>{
          Reply{r.request_id, proto::WatchReply{job(proto::JobState::kRunning, 3, 0.1)}},
          event(r.request_id, proto::JobState::kRunning, 3),
          event(r.request_id, proto::JobState::kRunning, 4),
          event(r.request_id, proto::JobState::kRunning, 7)};
    }
    std::string w;
    {
      std::lock_guard<std::mutex> lock(m);
      w = watch_rid;
    }
    return std::vector<Reply>{Reply{r.request_id, proto::StatusReply{job(proto::JobState::kRunning, 7, 0.9)}},
                              event(w, proto::JobState::kRunning, 7),  // already held after the status
                              event(w, proto::JobState::kFailed, 8)};
  });
  WatchArgs args;
  args.job_id = "j-1";
  args.exit_status = true;
  EXPECT_EQ(cmdWatch(options(server.endpoint()), args), toInt(ExitCode::kJobFailed));
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].type(), proto::RequestType::kWatch);
  EXPECT_EQ(seen[1].type(), proto::RequestType::kStatus);
}

TEST(Watch, QuietStreamAsksStatus) {
  FakeServer server([](const proto::Request& r, int) {
    if (r.type() == proto::RequestType::kWatch) {
      return std::vector<Reply>{Reply{r.request_id, proto::WatchReply{job(proto::JobState::kRunning, 1)}}};
    }
    return std::vector<Reply>{Reply{r.request_id, proto::StatusReply{job(proto::JobState::kCancelled, 2)}}};
  });
  WatchArgs args;
  args.job_id = "j-1";
  args.exit_status = true;
  EXPECT_EQ(cmdWatch(options(server.endpoint(), 100), args), toInt(ExitCode::kCancelled));
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[1].type(), proto::RequestType::kStatus);
}

TEST(Watch, ReconnectsWhenTheServerStopsAnswering) {
  FakeServer server([](const proto::Request& r, int n) {
    if (n == 0)
      return std::vector<Reply>{Reply{r.request_id, proto::WatchReply{job(proto::JobState::kRunning, 1)}}};
    if (n == 1) return std::vector<Reply>{};  // the status after the quiet stream is lost
    // A new watch on a new socket: the job has finished meanwhile.
    return std::vector<Reply>{
        Reply{r.request_id, proto::WatchReply{job(proto::JobState::kCompleted, 9, 1.0)}}};
  });
  WatchArgs args;
  args.job_id = "j-1";
  EXPECT_EQ(cmdWatch(options(server.endpoint(), 100, 3), args), 0);
  const auto seen = server.requests();
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[2].type(), proto::RequestType::kWatch);
}

TEST(Watch, WaitTimeoutIsExitNine) {
  FakeServer server([](const proto::Request& r, int) {
    if (r.type() == proto::RequestType::kWatch) {
      return std::vector<Reply>{Reply{r.request_id, proto::WatchReply{job(proto::JobState::kPending, 1)}}};
    }
    return std::vector<Reply>{Reply{r.request_id, proto::StatusReply{job(proto::JobState::kPending, 1)}}};
  });
  WatchArgs args;
  args.job_id = "j-1";
  args.wait_timeout_s = 0.3;
  EXPECT_EQ(cmdWatch(options(server.endpoint(), 100), args), toInt(ExitCode::kWatchTimeout));
}

TEST(Watch, UnknownJobIsNotFound) {
  FakeServer server([](const proto::Request& r, int) {
    Error e;
    e.code = ErrorCode::kNotFound;
    e.message = "no job j-1";
    e.path = "/job_id";
    return std::vector<Reply>{proto::errorReply(r.request_id, e)};
  });
  WatchArgs args;
  args.job_id = "j-1";
  EXPECT_EQ(cmdWatch(options(server.endpoint()), args), toInt(ExitCode::kNotFound));
}

}  // namespace
}  // namespace runout::client
