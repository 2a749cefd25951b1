// The remote backend's parts alone (docs/server.md "Remote workers"): its config section, the remote
// protocol's encode/decode pairs, the upload receiver's checks, bounds and resume rule on real files, and
// the backend's placement (jobs x threads <= cores), heartbeat loss, bye and reconnect, driven through its
// channel callback without sockets. The end-to-end test with real workers is tests/remote/remote_test.sh.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "remote_backend.h"  // internal to runoutd: server/runoutd/src is on this test's include path
#include "server/runoutd/options.h"
#include "server/runoutd/remote_protocol.h"
#include "server/runoutd/upload_receiver.h"
#include "server/runoutd/worker_protocol.h"

namespace runout::runoutd {
namespace {

namespace fs = std::filesystem;

fs::path tempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("runout-remote-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RemoteOptions, SectionIsReadAndBadValuesNameTheField) {
  const fs::path dir = tempDir("opts");
  const fs::path cfg = dir / "runoutd.json";
  const std::string key = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";
  std::ofstream(cfg) << R"({"backend": "remote", "remote": {"listen": "tcp://10.77.0.1:7200",
    "heartbeat_timeout_s": 5, "max_chunk_bytes": 65536, "max_files": 10, "max_job_output_bytes": 1048576,
    "worker_keys": [")" + key +
                            R"("]}})";
  auto o = parseOptions({"runoutd", "--config", cfg.string()});
  ASSERT_TRUE(o) << o.error().describe();
  EXPECT_EQ(o->options.backend, "remote");
  EXPECT_EQ(o->options.worker_bind, "tcp://10.77.0.1:7200");  // listen is the worker channel's endpoint
  EXPECT_DOUBLE_EQ(o->options.remote.heartbeat_timeout_s, 5);
  EXPECT_EQ(o->options.remote.max_chunk_bytes, 65536u);
  EXPECT_EQ(o->options.remote.max_files, 10u);
  EXPECT_EQ(o->options.remote.worker_keys, std::vector<std::string>{key});

  // Without worker keys an endpoint other machines reach is refused (unless --insecure).
  std::ofstream(cfg) << R"({"backend": "remote", "remote": {"listen": "tcp://0.0.0.0:7200"}})";
  auto open = parseOptions({"runoutd", "--config", cfg.string()});
  ASSERT_FALSE(open);
  EXPECT_NE(open.error().message.find("remote.worker_keys"), std::string::npos) << open.error().message;
  EXPECT_TRUE(parseOptions({"runoutd", "--config", cfg.string(), "--insecure"}));

  std::ofstream(cfg) << R"({"remote": {"worker_keys": ["short"]}})";
  auto bad_key = parseOptions({"runoutd", "--config", cfg.string()});
  ASSERT_FALSE(bad_key);
  EXPECT_NE(bad_key.error().message.find("/remote/worker_keys/0 must be a Z85 public key"),
            std::string::npos);
  std::ofstream(cfg) << R"({"remote": {"heartbeat_timeout_s": 0}})";
  auto range = parseOptions({"runoutd", "--config", cfg.string()});
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().message.find("/remote/heartbeat_timeout_s must be a number in [1, 3600]"),
            std::string::npos)
      << range.error().message;
  std::ofstream(cfg) << R"({"remote": {"heartbeat": 3}})";
  auto typo = parseOptions({"runoutd", "--config", cfg.string()});
  ASSERT_FALSE(typo);
  EXPECT_NE(typo.error().message.find("/remote/heartbeat is not a known key"), std::string::npos);
  fs::remove_all(dir);
}

TEST(RemoteProtocol, SessionAndServerMessagesRoundTrip) {
  RemoteControl hello;
  hello.kind = RemoteControl::Kind::kHello;
  hello.name = "node07";
  hello.cores = 8;
  hello.running = {"j-00000001/2"};
  auto back = decodeRemoteControl(encodeRemoteControl(hello));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, RemoteControl::Kind::kHello);
  EXPECT_EQ(back->name, "node07");
  EXPECT_EQ(back->cores, 8);
  EXPECT_EQ(back->running, hello.running);
  hello.cores = 0;  // a hello must offer at least one core
  EXPECT_FALSE(decodeRemoteControl(encodeRemoteControl(hello)));
  EXPECT_FALSE(decodeRemoteControl(R"({"type": "ready", "job_id": "j-1", "attempt": 1})"));

  ServerMessage assign;
  assign.kind = ServerMessage::Kind::kAssign;
  assign.job_id = "j-00000003";
  assign.attempt = 2;
  assign.token = "ab";
  assign.config = R"({"seed": 1})";
  assign.threads = 4;
  assign.max_files = 64;
  assign.max_output_bytes = 1u << 30;
  assign.max_wall_s = 7.5;
  auto a = decodeServerMessage(encodeServerMessage(assign));
  ASSERT_TRUE(a);
  EXPECT_EQ(a->kind, ServerMessage::Kind::kAssign);
  EXPECT_EQ(a->config, assign.config);
  EXPECT_EQ(a->threads, 4);
  EXPECT_EQ(a->max_output_bytes, 1u << 30);
  EXPECT_DOUBLE_EQ(a->max_wall_s, 7.5);
  assign.threads = 0;  // an assign always says how many cores
  EXPECT_FALSE(decodeServerMessage(encodeServerMessage(assign)));

  WorkerMessage chunk;
  chunk.kind = WorkerMessage::Kind::kChunk;
  chunk.job_id = "j-00000003";
  chunk.attempt = 2;
  chunk.file = "results.h5";
  chunk.offset = 1u << 20;
  chunk.sha256 = sha256Hex("x");
  auto c = decodeWorkerMessage(encodeWorkerMessage(chunk));
  ASSERT_TRUE(c);
  EXPECT_EQ(c->kind, WorkerMessage::Kind::kChunk);
  EXPECT_EQ(c->offset, 1u << 20);
  EXPECT_EQ(c->sha256, chunk.sha256);
  WorkerMessage done;
  done.kind = WorkerMessage::Kind::kDone;
  done.status = "at_rest";
  done.files = {"grains.csv", "summary.json"};
  auto d = decodeWorkerMessage(encodeWorkerMessage(done));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->files, done.files);
  // SHA-256 of "abc" (FIPS 180-2, appendix B.1).
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(UploadReceiver, ChunksInOrderResumeAtTheHeldOffsetAndCheckTheWholeFile) {
  const fs::path dir = tempDir("upload");
  UploadReceiver up((dir / ".upload-1").string(), UploadLimits{});
  const std::string a = "first chunk ", b = "second chunk";
  auto r = up.chunk("grains.csv", 0, a, sha256Hex(a));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->offset, a.size());
  // The same chunk again (its ack was lost): not written twice, the held offset is the answer.
  r = up.chunk("grains.csv", 0, a, sha256Hex(a));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->offset, a.size());
  // A chunk past the held offset (one was lost before it): not taken either.
  r = up.chunk("grains.csv", 100, b, sha256Hex(b));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->offset, a.size());
  // A wrong checksum: not written.
  r = up.chunk("grains.csv", a.size(), b, sha256Hex("something else"));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->offset, a.size());
  r = up.chunk("grains.csv", a.size(), b, sha256Hex(b));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->offset, a.size() + b.size());
  // The whole file's checksum is wrong: discarded, offset 0 (sent again).
  auto f = up.finish("grains.csv", a.size() + b.size(), sha256Hex("not it"));
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->committed);
  EXPECT_EQ(f->offset, 0u);
  ASSERT_TRUE(up.chunk("grains.csv", 0, a + b, sha256Hex(a + b)));
  f = up.finish("grains.csv", a.size() + b.size(), sha256Hex(a + b));
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->committed);
  // An empty file has no chunk, only its end.
  f = up.finish("empty.txt", 0, sha256Hex(""));
  ASSERT_TRUE(f && f->committed);
  EXPECT_FALSE(up.allCommitted({"grains.csv", "summary.json"}));
  EXPECT_TRUE(up.allCommitted({"grains.csv", "empty.txt"}));
  const fs::path job = dir / "job";
  fs::create_directories(job);
  std::ofstream(job / "grains.csv") << "an earlier attempt's file";
  ASSERT_TRUE(up.moveInto(job.string(), {"grains.csv", "empty.txt"}));
  EXPECT_EQ(readAll(job / "grains.csv"), a + b);
  EXPECT_TRUE(fs::exists(job / "empty.txt"));
  EXPECT_FALSE(fs::exists(dir / ".upload-1"));
  fs::remove_all(dir);
}

TEST(UploadReceiver, BoundsAndNamesRefuseTheUpload) {
  const fs::path dir = tempDir("bounds");
  UploadLimits limits;
  limits.max_chunk_bytes = 8;
  limits.max_files = 2;
  limits.max_total_bytes = 12;
  UploadReceiver up((dir / ".upload-1").string(), limits);
  const std::string big(9, 'x');
  auto r = up.chunk("a.csv", 0, big, sha256Hex(big));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kLimitExceeded);
  EXPECT_NE(r.error().message.find("remote.max_chunk_bytes"), std::string::npos);
  ASSERT_TRUE(up.chunk("a.csv", 0, "12345678", sha256Hex("12345678")));
  r = up.chunk("a.csv", 8, "12345", sha256Hex("12345"));
  ASSERT_FALSE(r);  // 13 bytes together: over the job's output bound
  EXPECT_NE(r.error().message.find("remote.max_job_output_bytes"), std::string::npos);
  EXPECT_EQ(up.totalBytes(), 8u);
  ASSERT_TRUE(up.chunk("b.csv", 0, "1", sha256Hex("1")));
  r = up.chunk("c.csv", 0, "1", sha256Hex("1"));
  ASSERT_FALSE(r);  // a third file
  EXPECT_NE(r.error().message.find("remote.max_files"), std::string::npos);
  for (const char* name : {"../escape", "sub/file", ".hidden", "manifest.json", ""}) {
    auto n = up.chunk(name, 0, "1", sha256Hex("1"));
    ASSERT_FALSE(n) << name;
    EXPECT_EQ(n.error().code, ErrorCode::kInvalidArgument) << name;
  }
  EXPECT_FALSE(fs::exists(dir / "escape"));
  up.discard();
  EXPECT_FALSE(fs::exists(dir / ".upload-1"));
  fs::remove_all(dir);
}

// The backend driven through its channel callback: what it would send to each worker is recorded.
class RemoteBackendTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = tempDir("backend");
    std::ofstream(dir_ / "config.json") << R"({"seed": 1})";
    RemoteOptions o;
    o.heartbeat_timeout_s = 1;
    backend_ = std::make_unique<RemoteBackend>(o, 0.2);
    backend_->attachChannel([this](const std::string& peer, const std::string& json) {
      sent_.emplace_back(peer, *decodeServerMessage(json));
      return true;
    });
  }
  void TearDown() override { fs::remove_all(dir_); }
  ServerMessage join(const std::string& peer, int cores, std::string session = "", std::string secret = "") {
    RemoteControl hello;
    hello.kind = RemoteControl::Kind::kHello;
    hello.name = peer;
    hello.cores = cores;
    hello.session = std::move(session);
    hello.session_secret = std::move(secret);
    backend_->onControl(peer, hello);
    return sent_.back().second;
  }
  void launch(int n, int threads, double max_wall_s = 0) {
    LaunchSpec s;
    s.max_time_limit_s = max_wall_s;
    s.job_id = "j-" + std::to_string(n);
    s.attempt = 1;
    s.identity = workerIdentity(s.job_id, 1);
    s.config_path = (dir_ / "config.json").string();
    s.secret = "token";
    s.threads = threads;
    ASSERT_TRUE(backend_->launch(s));
  }
  int assignsTo(const std::string& peer) {
    int n = 0;
    for (const auto& [p, m] : sent_) n += p == peer && m.kind == ServerMessage::Kind::kAssign ? 1 : 0;
    return n;
  }
  fs::path dir_;
  std::unique_ptr<RemoteBackend> backend_;
  std::vector<std::pair<std::string, ServerMessage>> sent_;
};

TEST_F(RemoteBackendTest, PlacesJobsWhileTheirThreadsFitEachWorker) {
  EXPECT_EQ(backend_->slots(), 0);  // no worker: nothing is claimed
  // runoutd's start-up line says this, not "0 concurrent jobs".
  EXPECT_EQ(backend_->capacity(), "jobs run on connected remote workers; 0 connected (0 cores)");
  const ServerMessage w1 = join("peer-a", 2);
  EXPECT_FALSE(w1.resumed);
  join("peer-b", 4);
  EXPECT_EQ(backend_->slots(), 6);
  EXPECT_EQ(backend_->capacity(), "jobs run on connected remote workers; 2 connected (6 cores)");
  launch(1, 3, 90);  // 3 threads: only peer-b has room; --max-job-wall-s 90
  launch(2, 0);      // every core of a worker: peer-a (peer-b has 1 left)
  launch(3, 1);      // 1 thread: peer-b's last core
  launch(4, 1);      // no room anywhere: waits
  backend_->poll();
  EXPECT_EQ(assignsTo("peer-b"), 2);
  EXPECT_EQ(assignsTo("peer-a"), 1);
  for (const auto& [peer, m] : sent_) {
    if (m.kind != ServerMessage::Kind::kAssign) continue;
    if (m.job_id == "j-1") {
      EXPECT_EQ(m.threads, 3);
      EXPECT_DOUBLE_EQ(m.max_wall_s, 90);  // the worker enforces the limit on its side too
    }
    if (m.job_id == "j-2") {
      EXPECT_EQ(m.threads, 2);  // "all" = the worker's 2 cores
    }
    EXPECT_NE(m.job_id, "j-4");
  }
  EXPECT_EQ(backend_->channelPeer("j-1/1"), "peer-b");
  EXPECT_EQ(backend_->channelPeer("j-4/1"), "");  // queued: no connection speaks for it
  // j-3 finishes: its core goes to j-4.
  backend_->finished("j-3/1");
  const auto ends = backend_->poll();
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_TRUE(ends[0].exit_ok);
  EXPECT_EQ(assignsTo("peer-b"), 3);
}

TEST_F(RemoteBackendTest, SilenceAndByeLoseTheAttemptsAReconnectKeepsThem) {
  const ServerMessage w = join("peer-a", 1);
  join("peer-b", 1);
  launch(1, 1);
  launch(2, 1);
  backend_->poll();
  const std::string a_job = backend_->channelPeer("j-1/1") == "peer-a" ? "j-1/1" : "j-2/1";
  const std::string b_job = a_job == "j-1/1" ? "j-2/1" : "j-1/1";
  // peer-a reconnects (a new routing id): its hello with the session secret keeps its attempt.
  const ServerMessage again = join("peer-a2", 1, w.session, w.session_secret);
  EXPECT_TRUE(again.resumed);
  EXPECT_EQ(backend_->channelPeer(a_job), "peer-a2");
  // A wrong secret is a new worker, not that one.
  EXPECT_FALSE(join("peer-x", 1, w.session, "wrong").resumed);
  // peer-b says bye: its attempt is lost (requeued) at once.
  RemoteControl bye;
  bye.kind = RemoteControl::Kind::kBye;
  const auto b_session = [&] {
    for (const auto& [peer, m] : sent_) {
      if (peer == "peer-b" && m.kind == ServerMessage::Kind::kWelcome) return m;
    }
    return ServerMessage{};
  }();
  bye.session = b_session.session;
  bye.session_secret = b_session.session_secret;
  backend_->onControl("peer-b", bye);
  auto ends = backend_->poll();
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(ends[0].identity, b_job);
  EXPECT_EQ(ends[0].how, AttemptEnd::How::kLost);
  // peer-a2 stays silent past the 1 s timeout: lost too.
  std::this_thread::sleep_for(std::chrono::milliseconds(1300));
  ends = backend_->poll();
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(ends[0].identity, a_job);
  EXPECT_EQ(ends[0].how, AttemptEnd::How::kLost);
  EXPECT_NE(ends[0].reason.find("silent"), std::string::npos) << ends[0].reason;
  // Its late heartbeat is told to join again.
  RemoteControl beat;
  beat.kind = RemoteControl::Kind::kHeartbeat;
  beat.session = w.session;
  beat.session_secret = w.session_secret;
  beat.running = {a_job};
  backend_->onControl("peer-a2", beat);
  EXPECT_EQ(sent_.back().second.kind, ServerMessage::Kind::kWelcome);
  EXPECT_FALSE(sent_.back().second.resumed);
  EXPECT_TRUE(sent_.back().second.session.empty());
}

}  // namespace
}  // namespace runout::runoutd
