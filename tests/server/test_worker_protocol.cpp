// The worker protocol's encode/decode pair (server/runoutd/worker_protocol.h): every message kind
// survives a round trip, and what the server must drop is dropped.
#include <gtest/gtest.h>

#include "server/runoutd/worker_protocol.h"

namespace runout::runoutd {
namespace {

WorkerMessage base(WorkerMessage::Kind kind) {
  WorkerMessage m;
  m.kind = kind;
  m.job_id = "j-00000007";
  m.attempt = 2;
  m.token = "0123456789abcdef";
  return m;
}

TEST(WorkerProtocol, ReadyRoundTrip) {
  WorkerMessage m = base(WorkerMessage::Kind::kReady);
  m.pid = 4242;
  m.host = "node01";
  const auto back = decodeWorkerMessage(encodeWorkerMessage(m));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, WorkerMessage::Kind::kReady);
  EXPECT_EQ(back->job_id, m.job_id);
  EXPECT_EQ(back->attempt, 2);
  EXPECT_EQ(back->token, m.token);
  EXPECT_EQ(back->pid, 4242);
  EXPECT_EQ(back->host, "node01");
}

TEST(WorkerProtocol, ProgressRoundTripWithAndWithoutPhase) {
  WorkerMessage m = base(WorkerMessage::Kind::kProgress);
  m.steps = 1234;
  m.progress.fraction = 0.25;
  m.progress.time_s = 0.5;
  m.progress.kinetic_energy_J = 3.5e-3;
  m.progress.eta_s = 12.0;
  m.progress.phase = "collapsing";
  m.progress.phase_fraction = 0.4;
  m.progress.phase_time_s = 0.25;
  m.progress.phase_estimate = "ke_decay";
  auto back = decodeWorkerMessage(encodeWorkerMessage(m));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, WorkerMessage::Kind::kProgress);
  EXPECT_EQ(back->steps, 1234);
  EXPECT_DOUBLE_EQ(back->progress.fraction, 0.25);
  EXPECT_DOUBLE_EQ(back->progress.time_s, 0.5);
  EXPECT_DOUBLE_EQ(back->progress.kinetic_energy_J, 3.5e-3);
  ASSERT_TRUE(back->progress.eta_s);
  EXPECT_DOUBLE_EQ(*back->progress.eta_s, 12.0);
  EXPECT_EQ(back->progress.phase, "collapsing");
  ASSERT_TRUE(back->progress.phase_fraction);
  EXPECT_DOUBLE_EQ(*back->progress.phase_fraction, 0.4);
  EXPECT_FALSE(back->progress.phase_eta_s);
  EXPECT_EQ(back->progress.phase_estimate, "ke_decay");

  m.progress.phase.reset();
  m.progress.eta_s.reset();
  back = decodeWorkerMessage(encodeWorkerMessage(m));
  ASSERT_TRUE(back);
  EXPECT_FALSE(back->progress.phase);
  EXPECT_FALSE(back->progress.eta_s);
}

TEST(WorkerProtocol, DoneRoundTripKeepsTheSummary) {
  WorkerMessage m = base(WorkerMessage::Kind::kDone);
  m.status = "at_rest";
  m.message = "settled";
  m.summary = {{"status", "at_rest"}, {"wall_s", 1.5}, {"runout", {{"alpha_eff", 0.7}}}};
  auto back = decodeWorkerMessage(encodeWorkerMessage(m));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, WorkerMessage::Kind::kDone);
  EXPECT_EQ(back->status, "at_rest");
  EXPECT_EQ(back->message, "settled");
  EXPECT_EQ(back->summary, m.summary);
  m.summary = nullptr;
  m.status = "error";
  back = decodeWorkerMessage(encodeWorkerMessage(m));
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->summary.is_null());
}

TEST(WorkerProtocol, MalformedFramesAreDropped) {
  EXPECT_FALSE(decodeWorkerMessage("not json"));
  EXPECT_FALSE(decodeWorkerMessage("[]"));
  EXPECT_FALSE(decodeWorkerMessage(R"({"type":"ready","attempt":1})"));                 // no job_id
  EXPECT_FALSE(decodeWorkerMessage(R"({"type":"ready","job_id":"j","attempt":"1"})"));  // attempt a string
  EXPECT_FALSE(decodeWorkerMessage(R"({"type":"done","job_id":"j","attempt":1})"));     // done, no status
  EXPECT_FALSE(decodeWorkerMessage(R"({"type":"hello","job_id":"j","attempt":1})"));    // unknown type
  // Out-of-range progress is clamped, an unknown phase dropped.
  const auto p = decodeWorkerMessage(
      R"({"type":"progress","job_id":"j","attempt":1,"fraction":7,"time_s":-1,"phase":"dancing"})");
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->progress.fraction, 1.0);
  EXPECT_DOUBLE_EQ(p->progress.time_s, 0.0);
  EXPECT_FALSE(p->progress.phase);
}

TEST(WorkerProtocol, CommandRoundTrip) {
  EXPECT_EQ(decodeWorkerCommand(encodeWorkerCommand(WorkerCommand::kCancel)), WorkerCommand::kCancel);
  EXPECT_FALSE(decodeWorkerCommand(R"({"type":"dance"})"));
  EXPECT_FALSE(decodeWorkerCommand("cancel"));
}

}  // namespace
}  // namespace runout::runoutd
