// runoutd's request handlers alone: no sockets, a JobStore in a temporary folder.
#include <gtest/gtest.h>

#include "server/runoutd/handlers.h"
#include "server/runoutd/options.h"
#include "server/runoutd/process.h"
#include "test_server_harness.h"

namespace runout::testing {
namespace {

using runoutd::HandlerOutcome;

class Handlers : public ::testing::Test {
 protected:
  void SetUp() override {
    auto s = store::JobStore::open(dir_.path());
    ASSERT_TRUE(s.ok()) << s.error().describe();
    store_.emplace(std::move(*s));
    runoutd::HandlerConfig config;
    config.engine_version = "test-engine";
    config.data_dir = dir_.path();
    handler_.emplace(*store_, book_, config);
  }

  json call(json body) {
    if (!body.contains("request_id")) body["request_id"] = "t";
    if (!body.contains("user")) body["user"] = "alice";
    last_ = handler_->handleFrames(proto::encodeEnvelope(body));
    return proto::encodeReply(last_.reply);
  }

  TempDir dir_;
  std::optional<store::JobStore> store_;
  runoutd::JobBook book_;
  std::optional<runoutd::RequestHandler> handler_;
  HandlerOutcome last_;
};

TEST_F(Handlers, SubmitStatusWatchCancel) {
  json r = call({{"type", "submit"}, {"idempotency_key", "k"}, {"config", tinySphere(1)}});
  ASSERT_TRUE(r["ok"]) << r.dump();
  EXPECT_TRUE(last_.effects.schedule);
  const std::string id = r["job"]["job_id"];
  EXPECT_EQ(r["job"]["seq"], 1);
  json w = call({{"type", "watch"}, {"job_id", id}});
  ASSERT_TRUE(w["ok"]);
  ASSERT_TRUE(last_.effects.watch_job.has_value());
  EXPECT_EQ(*last_.effects.watch_job, id);
  json c = call({{"type", "cancel"}, {"job_id", id}});
  EXPECT_EQ(c["jobs"][0]["state"], "CANCELLED");
  EXPECT_EQ(c["jobs"][0]["seq"], 2);  // the state change bumped it
  ASSERT_EQ(last_.effects.changed.size(), 1u);
  EXPECT_TRUE(last_.effects.stop_jobs.empty());
  // A terminal job's watch is the reply alone.
  call({{"type", "watch"}, {"job_id", id}});
  EXPECT_FALSE(last_.effects.watch_job.has_value());
}

TEST_F(Handlers, CancelOfARunningJobAsksTheTransportToStopIt) {
  const std::string id =
      call({{"type", "submit"}, {"idempotency_key", "k"}, {"config", tinySphere(1)}})["job"]["job_id"];
  ASSERT_TRUE(store_->claimNext("w").ok());
  json c = call({{"type", "cancel"}, {"job_id", id}});
  EXPECT_EQ(c["jobs"][0]["state"], "RUNNING");
  ASSERT_EQ(last_.effects.stop_jobs.size(), 1u);
  EXPECT_EQ(last_.effects.stop_jobs[0], id);
}

TEST_F(Handlers, DecodeErrorsAreReplies) {
  last_ = handler_->handleFrames({"RUNOUT01", "{"});
  EXPECT_FALSE(last_.reply.ok());
  EXPECT_EQ(std::get<Error>(last_.reply.body).code, ErrorCode::kParseError);
  last_ = handler_->handleFrames({});
  EXPECT_EQ(std::get<Error>(last_.reply.body).code, ErrorCode::kBadEnvelope);
  json r = call({{"type", "status"}, {"request_id", "x7"}, {"job_id", 1}});
  EXPECT_EQ(r["request_id"], "x7");
  EXPECT_EQ(r["error"]["code"], "wrong_type");
}

TEST_F(Handlers, ResultOfAPendingJobIsAConflict) {
  const std::string id =
      call({{"type", "submit"}, {"idempotency_key", "k"}, {"config", tinySphere(1)}})["job"]["job_id"];
  json r = call({{"type", "result"}, {"job_id", id}});
  EXPECT_EQ(r["error"]["code"], "conflict");
  EXPECT_NE(r["error"]["message"].get<std::string>().find("PENDING"), std::string::npos);
}

// The JobBook forgets finished jobs beyond its bound (a slow leak otherwise: an entry per job ever run),
// keeps running and recent ones exact, and answers a forgotten one as a restarted server would.
TEST(JobBook, KeepsRecentTerminalJobsOnlyAndLiveOnesAlways) {
  runoutd::JobBook book;
  const auto record = [](long long i, store::JobState state) {
    store::JobRecord j;
    j.id = numbered("j-", i);
    j.state = state;
    j.attempts = state == store::JobState::kPending ? 0 : 1;
    return j;
  };
  store::JobRecord live = record(0, store::JobState::kRunning);
  for (int k = 0; k < 5; ++k) book.bump(live);  // progress events
  const std::size_t n = 3 * runoutd::JobBook::kTerminalKept;
  for (std::size_t i = 1; i <= n; ++i) {
    store::JobRecord j = record(static_cast<long long>(i), store::JobState::kRunning);
    book.bump(j);  // a progress event while it runs
    j.state = store::JobState::kCompleted;
    book.bump(j);  // the state change to COMPLETED
    proto::Progress p;
    p.fraction = 1.0;
    p.time_s = 0.5;
    book.setProgress(j.id, p);
  }
  // The running job and the newest kTerminalKept finished ones; the older finished ones are gone.
  EXPECT_EQ(book.size(), runoutd::JobBook::kTerminalKept + 1);
  EXPECT_EQ(book.seq(live), 2u + 5u);
  const store::JobRecord newest = record(static_cast<long long>(n), store::JobState::kCompleted);
  EXPECT_EQ(book.seq(newest), 2u + 2u);  // exact: derived 3 would miss the progress event
  EXPECT_EQ(book.progress(newest).time_s, 0.5);
  const store::JobRecord oldest = record(1, store::JobState::kCompleted);
  EXPECT_EQ(book.seq(oldest), 3u);  // as after a restart: 1 + attempts + 1
  EXPECT_EQ(book.progress(oldest).fraction, 1.0);
  EXPECT_EQ(book.progress(oldest).time_s, 0.0);
  EXPECT_EQ(book.size(), runoutd::JobBook::kTerminalKept + 1);  // seeing it again evicted another
}

TEST(RunoutdOptions, ParsesFlagsAndRejectsBadOnes) {
  auto o = runoutd::parseOptions({"runoutd", "--bind", "tcp://127.0.0.1:0", "--jobs", "3", "--data-dir",
                                  "/tmp/x", "--max-message-bytes", "65536"});
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(o->options.bind, "tcp://127.0.0.1:0");
  EXPECT_EQ(o->options.jobs, 3);
  EXPECT_EQ(o->options.max_message_bytes, 65536u);
  EXPECT_FALSE(runoutd::parseOptions({"runoutd", "--jobs", "-1"}).ok());
  EXPECT_FALSE(runoutd::parseOptions({"runoutd", "--nope", "1"}).ok());
  EXPECT_FALSE(runoutd::parseOptions({"runoutd", "--bind"}).ok());
  auto d = runoutd::parseOptions({"runoutd"});
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->options.data_dir, runoutd::defaultDataDir());
  EXPECT_GE(d->options.jobs, 1);
}

TEST(RunoutdProcess, DescribesExits) {
  EXPECT_EQ(runoutd::describeExit(SIGKILL), "worker killed by signal 9 (SIGKILL)");  // WIFSIGNALED encoding
  EXPECT_EQ(runoutd::describeExit(3 << 8), "worker exited with code 3 before reporting a result");
}

}  // namespace
}  // namespace runout::testing
