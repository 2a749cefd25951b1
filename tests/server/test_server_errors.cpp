// runoutd's answers to bad input, one test per class: each is an error reply with a stable code
// (PROTOCOL.md section 6), never a crash, and the server keeps serving afterwards.
#include <gtest/gtest.h>

#include "test_server_harness.h"

namespace runout::testing {
namespace {

class RunoutdErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(
        dir_.path(), std::vector<std::string>{"--jobs", "0", "--max-message-bytes", "4096"});
    client_ = std::make_unique<TestClient>(ctx_, server_->endpoint());
  }
  void TearDown() override {
    // Whatever came before, the server still answers.
    json pong = client_->request({{"type", "ping"}});
    EXPECT_TRUE(pong["ok"]) << pong.dump();
  }

  /// Sends raw frames; returns the error reply's body.
  json rawError(const std::vector<std::string>& frames) {
    client_->sendFrames(frames);
    auto reply = client_->recvReplyFrames(10s);
    if (!reply) throw std::runtime_error("no reply");
    EXPECT_EQ((*reply)[0], "RUNOUT01");
    json body = json::parse((*reply)[1]);
    EXPECT_FALSE(body["ok"]);
    EXPECT_EQ(body["type"], "error");
    return body;
  }

  TempDir dir_;
  zmq::context_t ctx_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<TestClient> client_;
};

TEST_F(RunoutdErrors, MalformedFrames) {
  EXPECT_EQ(rawError({"hello"})["error"]["code"], "bad_envelope");     // no signature
  EXPECT_EQ(rawError({"RUNOUT01"})["error"]["code"], "bad_envelope");  // no JSON frame
  EXPECT_EQ(rawError({"RUNOUT02", "{}"})["error"]["code"], "version_mismatch");
  json binary = rawError({"RUNOUT01", R"({"type":"ping","request_id":"b1","user":"alice"})", "bytes"});
  EXPECT_EQ(binary["error"]["code"], "bad_envelope");  // requests carry no binary frames
}

TEST_F(RunoutdErrors, NonJson) {
  json r = rawError({"RUNOUT01", "{not json"});
  EXPECT_EQ(r["error"]["code"], "parse_error");
  EXPECT_EQ(r["request_id"], "");
  EXPECT_EQ(rawError({"RUNOUT01", "[1, 2]"})["error"]["code"], "wrong_type");  // not an object
  EXPECT_EQ(rawError({"RUNOUT01", "\xff\xfe"})["error"]["code"], "parse_error");
}

TEST_F(RunoutdErrors, WrongTypes) {
  json r = client_->request({{"type", "status"}, {"job_id", 42}});
  EXPECT_EQ(r["error"]["code"], "wrong_type");
  EXPECT_EQ(r["error"]["path"], "/job_id");
  json s = client_->request({{"type", "submit"}, {"idempotency_key", "k"}, {"config", "not an object"}});
  EXPECT_EQ(s["error"]["code"], "wrong_type");
  json c = client_->request({{"type", "submit"}, {"idempotency_key", "k"}, {"config", tinySphere(1)}});
  c = client_->request(
      {{"type", "submit"},
       {"idempotency_key", "k3"},
       {"config",
        {{"grain_model", "sphere"}, {"d_m", 0.002}, {"R_i_over_d", 2}, {"alpha", 1}, {"mu_p", 3.0}}}});
  EXPECT_EQ(c["error"]["code"], "out_of_range");
  EXPECT_EQ(c["error"]["path"], "/config/mu_p");
}

TEST_F(RunoutdErrors, UnknownRequestTypeAndField) {
  json r = client_->request({{"type", "frobnicate"}});
  EXPECT_EQ(r["error"]["code"], "unknown_request");
  EXPECT_EQ(r["error"]["path"], "/type");
  json f = client_->request({{"type", "ping"}, {"verbose", true}});
  EXPECT_EQ(f["error"]["code"], "unknown_field");
  json m = client_->request({{"type", "status"}});
  EXPECT_EQ(m["error"]["code"], "missing_field");
}

TEST_F(RunoutdErrors, MessageOverTheSizeLimit) {
  json big = {{"type", "ping"}, {"request_id", "big"}, {"user", "alice"}, {"pad", std::string(5000, 'x')}};
  json r = rawError(proto::encodeEnvelope(big));
  EXPECT_EQ(r["error"]["code"], "limit_exceeded");
  json hello = client_->request({{"type", "hello"}, {"protocol_version", 1}});
  EXPECT_EQ(hello["limits"]["max_message_bytes"], 4096);
}

TEST_F(RunoutdErrors, FarLargerMessageDropsOnlyThatConnection) {
  // Past ZMQ_MAXMSGSIZE (the limit plus 64 KiB) the connection is dropped instead of read: no reply.
  TestClient flood(ctx_, server_->endpoint());
  json huge = {
      {"type", "ping"}, {"request_id", "huge"}, {"user", "alice"}, {"pad", std::string(200000, 'x')}};
  flood.sendFrames(proto::encodeEnvelope(huge));
  EXPECT_FALSE(flood.recvReplyFrames(500ms).has_value());
  // Everyone else is served (TearDown pings too).
  EXPECT_TRUE(client_->request({{"type", "ping"}})["ok"]);
}

TEST_F(RunoutdErrors, ReqSocketsWork) {
  // A REQ client's empty delimiter frame is accepted and echoed back.
  zmq::socket_t req(ctx_, zmq::socket_type::req);
  req.set(zmq::sockopt::linger, 0);
  req.connect(server_->endpoint());
  const auto frames = proto::encodeEnvelope({{"type", "ping"}, {"request_id", "q1"}, {"user", "alice"}});
  req.send(zmq::buffer(frames[0]), zmq::send_flags::sndmore);
  req.send(zmq::buffer(frames[1]), zmq::send_flags::none);
  zmq::pollitem_t item{req.handle(), 0, ZMQ_POLLIN, 0};
  zmq::poll(&item, 1, 10s);
  ASSERT_TRUE(item.revents & ZMQ_POLLIN);
  std::vector<zmq::message_t> parts;
  ASSERT_TRUE(zmq::recv_multipart(req, std::back_inserter(parts)));
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].to_string(), "RUNOUT01");
  const json body = json::parse(parts[1].to_string());
  EXPECT_EQ(body["request_id"], "q1");
  EXPECT_TRUE(body["ok"]);
}

TEST_F(RunoutdErrors, UnknownJobIds) {
  for (const char* type : {"status", "watch", "cancel", "result"}) {
    json r = client_->request({{"type", type}, {"job_id", "j-99999999"}});
    EXPECT_EQ(r["error"]["code"], "not_found") << type;
    EXPECT_EQ(r["error"]["path"], "/job_id") << type;
  }
  EXPECT_EQ(client_->request({{"type", "cancel"}, {"sweep_id", "s-00000042"}})["error"]["code"], "not_found");
  EXPECT_EQ(
      client_->request({{"type", "fetch"}, {"job_id", "j-1"}, {"file", "summary.json"}})["error"]["code"],
      "not_found");
}

TEST_F(RunoutdErrors, AnotherUsersJobIsNotFound) {
  const std::string id = client_->submit(tinySphere(1), "mine");
  TestClient mallory(ctx_, server_->endpoint(), "mallory");
  for (const char* type : {"status", "watch", "cancel", "result"}) {
    json r = mallory.request({{"type", type}, {"job_id", id}});
    EXPECT_EQ(r["error"]["code"], "not_found") << type;
  }
  // The owner's job is untouched (still PENDING: --jobs 0), and the owner sees it.
  EXPECT_EQ(client_->request({{"type", "status"}, {"job_id", id}})["job"]["state"], "PENDING");
  // Not COMPLETED yet: result and fetch are conflicts for the owner.
  EXPECT_EQ(client_->request({{"type", "result"}, {"job_id", id}})["error"]["code"], "conflict");
}

TEST_F(RunoutdErrors, IdempotencyKeyReusedWithAnotherConfig) {
  client_->submit(tinySphere(1), "same-key");
  json r = client_->request({{"type", "submit"}, {"idempotency_key", "same-key"}, {"config", tinySphere(2)}});
  EXPECT_EQ(r["error"]["code"], "conflict");
  EXPECT_EQ(r["error"]["path"], "/idempotency_key");
}

TEST_F(RunoutdErrors, BadNamesAndVersions) {
  EXPECT_EQ(client_->request({{"type", "status"}, {"job_id", "../etc"}})["error"]["code"],
            "invalid_argument");
  EXPECT_EQ(client_->request({{"type", "ping"}, {"user", ""}})["error"]["code"], "invalid_argument");
  json v = client_->request({{"type", "hello"}, {"protocol_version", 2}});
  EXPECT_EQ(v["error"]["code"], "version_mismatch");
}

}  // namespace
}  // namespace runout::testing
