// runoutd on a shared machine, end to end: CURVE + ZAP client authentication against a users file
// (no key, an unknown key, another user's name, admins, reloading), the worker channel (a forged `done`
// from another local peer changes nothing; the secret is not in argv), the per-user result cache, and
// the start-up refusals (a non-loopback bind without keys). Real runoutd and runout-worker processes.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <zmq.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "test_server_harness.h"

namespace runout::testing {
namespace {

struct KeyPair {
  std::string public_key, secret_key;
};

KeyPair newKeyPair() {
  char pub[41] = {}, sec[41] = {};
  if (zmq_curve_keypair(pub, sec) != 0) throw std::runtime_error("zmq_curve_keypair failed");
  return {pub, sec};
}

void writeUsers(const std::string& path,
                const std::vector<std::tuple<std::string, KeyPair, std::string>>& users) {
  json list = json::array();
  for (const auto& [name, key, role] : users)
    list.push_back({{"name", name}, {"public_key", key.public_key}, {"role", role}});
  const std::string tmp = path + ".tmp";
  std::ofstream(tmp) << json{{"schema", "runout.users/1"}, {"users", list}}.dump(2);
  std::filesystem::rename(tmp, path);
}

unsigned modeOf(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return 0xffff;
  return st.st_mode & 0777;
}

std::string serverPublic(const std::string& data_dir) {
  return json::parse(readFile(data_dir + "/server.pub"))["public_key"];
}

/// True when a request on this client gets no reply within `wait` (the handshake was refused).
bool refused(TestClient& client, std::chrono::milliseconds wait = 1500ms) {
  try {
    client.request({{"type", "ping"}}, wait);
    return false;
  } catch (const std::runtime_error&) {
    return true;
  }
}

/// A sphere column that runs for many seconds (held "not at rest" by a long stop_hold_s).
json longSphere(std::uint64_t seed) {
  json c = tinySphere(seed, 60.0);
  c["stop_hold_s"] = 10.0;
  return c;
}

class RunoutdAuth : public ::testing::Test {
 protected:
  void SetUp() override {
    users_path_ = users_dir_.path() + "/users.json";
    writeUsers(users_path_, {{"alice", alice_, "user"}, {"carol", carol_, "admin"}});
  }
  ClientCurve curveOf(const KeyPair& k, const std::string& data_dir) {
    return {serverPublic(data_dir), k.public_key, k.secret_key};
  }

  TempDir users_dir_;
  std::string users_path_;
  KeyPair alice_ = newKeyPair(), carol_ = newKeyPair(), bob_ = newKeyPair(), stranger_ = newKeyPair();
};

TEST_F(RunoutdAuth, RefusesNoKeyUnknownKeyAndAnotherUsersName) {
  TempDir dir;
  const std::string log = users_dir_.path() + "/runoutd.log";
  ServerProcess server(dir.path(), {"--jobs", "0", "--users", users_path_}, log);
  // The server made its keypair: the secret private, the public one readable.
  EXPECT_EQ(modeOf(dir.path() + "/server_key.json"), 0600u);
  EXPECT_EQ(modeOf(dir.path() + "/server.pub"), 0644u);
  EXPECT_EQ(modeOf(dir.path()), 0700u);
  zmq::context_t ctx;

  // No key: a plain client gets no reply (the CURVE handshake never completes).
  TestClient plain(ctx, server.endpoint(), "alice");
  EXPECT_TRUE(refused(plain));
  // An unknown key: the ZAP handler refuses it.
  const ClientCurve stranger = curveOf(stranger_, dir.path());
  TestClient unknown(ctx, server.endpoint(), "alice", &stranger);
  EXPECT_TRUE(refused(unknown));
  // A listed key with the wrong server key: the client cannot even finish its half.
  ClientCurve wrong_server = curveOf(alice_, dir.path());
  wrong_server.server_public = newKeyPair().public_key;
  TestClient confused(ctx, server.endpoint(), "alice", &wrong_server);
  EXPECT_TRUE(refused(confused));

  // Alice's key: served as alice.
  const ClientCurve alice_keys = curveOf(alice_, dir.path());
  TestClient alice(ctx, server.endpoint(), "alice", &alice_keys);
  json hello = alice.request({{"type", "hello"}, {"protocol_version", 1}});
  ASSERT_TRUE(hello["ok"]) << hello.dump();
  EXPECT_EQ(hello["user"], "alice");
  const std::string id = alice.submit(tinySphere(1), "k1");
  // Alice's key naming bob: forbidden at /user, for every request type, and nothing is done.
  for (json body :
       {json{{"type", "submit"}, {"idempotency_key", "k2"}, {"config", tinySphere(2)}},
        json{{"type", "list"}}, json{{"type", "ping"}}, json{{"type", "status"}, {"job_id", id}}}) {
    body["user"] = "bob";
    json r = alice.request(body);
    EXPECT_FALSE(r["ok"]) << r.dump();
    EXPECT_EQ(r["error"]["code"], "forbidden") << r.dump();
    EXPECT_EQ(r["error"]["path"], "/user") << r.dump();
  }
  EXPECT_EQ(alice.request({{"type", "list"}})["jobs"].size(), 1u);
  // Listing another owner is still forbidden for a user.
  json other = alice.request({{"type", "list"}, {"owner", "carol"}});
  EXPECT_EQ(other["error"]["code"], "forbidden") << other.dump();

  // Carol is an admin: she may act as alice and list alice's jobs.
  const ClientCurve carol_keys = curveOf(carol_, dir.path());
  TestClient carol(ctx, server.endpoint(), "carol", &carol_keys);
  json listed = carol.request({{"type", "list"}, {"owner", "alice"}});
  ASSERT_TRUE(listed["ok"]) << listed.dump();
  ASSERT_EQ(listed["jobs"].size(), 1u);
  EXPECT_EQ(listed["jobs"][0]["job_id"], id);
  json as_alice = carol.request({{"type", "status"}, {"job_id", id}, {"user", "alice"}});
  EXPECT_TRUE(as_alice["ok"]) << as_alice.dump();
  EXPECT_TRUE(carol.request({{"type", "list"}})["jobs"].empty());  // her own: none

  // The refusals are in the log, with the key.
  const std::string text = readFile(log);
  EXPECT_NE(text.find("refused a connection"), std::string::npos) << text;
  EXPECT_NE(text.find(stranger_.public_key), std::string::npos) << text;
}

TEST_F(RunoutdAuth, UsersFileReloadsOnSighupAndOnChange) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0", "--users", users_path_});
  zmq::context_t ctx;
  const ClientCurve bob_keys = curveOf(bob_, dir.path());
  {
    TestClient bob(ctx, server.endpoint(), "bob", &bob_keys);
    EXPECT_TRUE(refused(bob));
  }
  writeUsers(users_path_, {{"alice", alice_, "user"}, {"bob", bob_, "user"}});
  ::kill(server.pid(), SIGHUP);
  // Bob's key is accepted once the file is reloaded (SIGHUP, or the mtime check within about a second).
  bool served = false;
  for (int i = 0; i < 20 && !served; ++i) {
    TestClient bob(ctx, server.endpoint(), "bob", &bob_keys);
    served = !refused(bob, 500ms);
  }
  EXPECT_TRUE(served);

  // Removing alice's key (without a signal: the mtime check) also ends her open connection's rights.
  const ClientCurve alice_keys = curveOf(alice_, dir.path());
  TestClient alice(ctx, server.endpoint(), "alice", &alice_keys);
  ASSERT_TRUE(alice.request({{"type", "ping"}})["ok"]);
  std::this_thread::sleep_for(1100ms);  // a new mtime second, so the change is seen
  writeUsers(users_path_, {{"bob", bob_, "user"}});
  bool forbidden = false;
  for (int i = 0; i < 40 && !forbidden; ++i) {
    json r = alice.request({{"type", "ping"}});
    forbidden = !r.value("ok", true) && r["error"]["code"] == "forbidden";
    if (!forbidden) std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(forbidden);
}

// Issue 13: quotas exempt admins, and an admin is whoever the users file says is one (no --admin here).
TEST_F(RunoutdAuth, UsersFileAdminsAreExemptFromQuotas) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "0", "--users", users_path_, "--quota-queued-jobs", "2"});
  zmq::context_t ctx;
  const ClientCurve alice_keys = curveOf(alice_, dir.path());
  const ClientCurve carol_keys = curveOf(carol_, dir.path());
  TestClient alice(ctx, server.endpoint(), "alice", &alice_keys);
  TestClient carol(ctx, server.endpoint(), "carol", &carol_keys);
  const auto submitAs = [](TestClient& c, int i) {
    return c.request({{"type", "submit"},
                      {"idempotency_key", numbered("q", i)},
                      {"config", tinySphere(static_cast<std::uint64_t>(i))}});
  };
  // Alice (role user) is held to 2 queued jobs.
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(submitAs(alice, i).value("ok", false));
  json over = submitAs(alice, 2);
  EXPECT_EQ(over["error"]["code"], "quota_exceeded") << over.dump();
  // Carol (role admin) is not: 4 queued jobs with a quota of 2.
  for (int i = 0; i < 4; ++i) {
    json r = submitAs(carol, i);
    EXPECT_TRUE(r.value("ok", false)) << r.dump();
  }
  // Carol acting as alice is served as alice, whose quota it is (the exemption is the user's, not the key's).
  json as_alice = carol.request(
      {{"type", "submit"}, {"idempotency_key", "q9"}, {"config", tinySphere(9)}, {"user", "alice"}});
  EXPECT_EQ(as_alice["error"]["code"], "quota_exceeded") << as_alice.dump();

  // Demoted by a reload, carol has the quota like anyone: her next submit is refused.
  writeUsers(users_path_, {{"alice", alice_, "user"}, {"carol", carol_, "user"}});
  ::kill(server.pid(), SIGHUP);
  bool refused_now = false;
  for (int i = 10; i < 50 && !refused_now; ++i) {
    json r = submitAs(carol, i);
    refused_now = r.contains("error") && r["error"]["code"] == "quota_exceeded";
    if (!refused_now) std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(refused_now);
}
TEST_F(RunoutdAuth, NonLoopbackBindNeedsUsersOrInsecure) {
  TempDir dir;
  auto [code, err] = runToExit({"--bind", "tcp://0.0.0.0:0", "--data-dir", dir.path()});
  EXPECT_EQ(code, 2) << err;
  EXPECT_NE(err.find("--insecure"), std::string::npos) << err;
  EXPECT_NE(err.find("--users"), std::string::npos) << err;
  // A users file that does not parse stops the start (no half-configured server).
  std::ofstream(users_dir_.path() + "/bad.json")
      << R"({"schema": "runout.users/1", "users": [{"name": "x"}]})";
  auto [code2, err2] = runToExit(
      {"--bind", "tcp://127.0.0.1:0", "--data-dir", dir.path(), "--users", users_dir_.path() + "/bad.json"});
  EXPECT_EQ(code2, 1) << err2;
  EXPECT_NE(err2.find("/users/0/public_key"), std::string::npos) << err2;
}

/// The worker endpoint, from a worker's argv (the same place a local attacker would read it).
std::string workerEndpointOf(pid_t worker) {
  const std::string cmdline = readFile("/proc/" + std::to_string(worker) + "/cmdline");
  std::vector<std::string> args;
  std::string cur;
  for (char c : cmdline) {
    if (c == '\0') {
      args.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--endpoint") return args[i + 1];
  }
  return "";
}

TEST(RunoutdWorkerChannel, ForgedDoneFromAnotherPeerChangesNothing) {
  TempDir dir;
  const std::string log = dir.path() + "/runoutd.log";
  ServerProcess server(dir.path() + "/data", {"--jobs", "1", "--progress-interval-s", "0.2"}, log);
  zmq::context_t ctx;
  TestClient alice(ctx, server.endpoint(), "alice");
  const std::string id = alice.submit(longSphere(3), "long");
  ASSERT_EQ(id, "j-00000001");
  std::vector<pid_t> workers;
  for (int i = 0; i < 100 && workers.empty(); ++i) {
    workers = server.workerPids();
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(workers.size(), 1u);
  const std::string endpoint = workerEndpointOf(workers[0]);
  ASSERT_FALSE(endpoint.empty());
  // The secret is not in argv.
  const std::string cmdline = readFile("/proc/" + std::to_string(workers[0]) + "/cmdline");
  EXPECT_EQ(cmdline.find("RUNOUT_WORKER_SECRET"), std::string::npos);
  // The worker blanks it in its environment block as its first step (polled: it may not have got there).
  std::string value;
  for (int i = 0; i < 100; ++i) {
    const std::string environ_text = readFile("/proc/" + std::to_string(workers[0]) + "/environ");
    const auto at = environ_text.find("RUNOUT_WORKER_SECRET=");
    value = at == std::string::npos ? "" : environ_text.substr(at + 21, 64);
    if (value.find_first_not_of('x') == std::string::npos) break;
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(value.find_first_not_of('x'), std::string::npos) << "secret still readable: " << value;

  // The forger: a DEALER with the worker's old identity, sending ready and done without the token, with
  // a wrong token, and with the worker's ids.
  zmq::socket_t forger(ctx, zmq::socket_type::dealer);
  forger.set(zmq::sockopt::routing_id, std::string("j-00000001/1"));
  forger.set(zmq::sockopt::linger, 0);
  forger.connect(endpoint);
  const json summary = {{"status", "at_rest"}, {"runout", 999}, {"message", "forged"}};
  for (const json& token : {json(nullptr), json("00"), json(std::string(64, 'a'))}) {
    for (const char* type : {"ready", "done"}) {
      json m = {{"type", type},        {"job_id", id},       {"attempt", 1}, {"status", "at_rest"},
                {"message", "forged"}, {"summary", summary}, {"pid", 1}};
      if (!token.is_null()) m["token"] = token;
      forger.send(zmq::buffer(std::string("RUNOUTW1")), zmq::send_flags::sndmore);
      forger.send(zmq::buffer(m.dump()), zmq::send_flags::none);
    }
  }
  std::this_thread::sleep_for(1500ms);
  json status = alice.request({{"type", "status"}, {"job_id", id}});
  ASSERT_TRUE(status["ok"]);
  EXPECT_EQ(status["job"]["state"], "RUNNING") << status.dump();
  // The real worker still runs and still reports: the forgery did not take its place.
  EXPECT_EQ(server.workerPids().size(), 1u);
  // A cancel still reaches the real worker and ends the job CANCELLED (not COMPLETED with 999).
  json cancel = alice.request({{"type", "cancel"}, {"job_id", id}});
  ASSERT_TRUE(cancel["ok"]) << cancel.dump();
  auto done = alice.waitTerminal({id}, 30s);
  EXPECT_EQ(done[id]["state"], "CANCELLED") << done[id].dump();
  const std::string text = readFile(log);
  EXPECT_NE(text.find("dropped a worker message for j-00000001/1"), std::string::npos) << text;
  EXPECT_NE(text.find("wrong token"), std::string::npos) << text;
}

TEST(RunoutdCache, BobCannotLearnFromTheCacheThatAliceRanAConfig) {
  TempDir dir;
  ServerProcess server(dir.path(), {"--jobs", "1"});
  zmq::context_t ctx;
  TestClient alice(ctx, server.endpoint(), "alice");
  TestClient bob(ctx, server.endpoint(), "bob");
  const std::string a = alice.submit(tinySphere(11), "a1");
  ASSERT_EQ(alice.waitTerminal({a}, 60s)[a]["state"], "COMPLETED");

  // Bob submits the same config: a fresh job of his that runs (attempts 1), not a cache hit.
  json r = bob.request({{"type", "submit"}, {"idempotency_key", "b1"}, {"config", tinySphere(11)}});
  ASSERT_TRUE(r["ok"]) << r.dump();
  EXPECT_EQ(r["job"]["state"], "PENDING") << r.dump();
  EXPECT_EQ(r["job"]["attempts"], 0);
  const std::string b = r["job"]["job_id"];
  auto done = bob.waitTerminal({b}, 60s);
  ASSERT_EQ(done[b]["state"], "COMPLETED");
  json status = bob.request({{"type", "status"}, {"job_id", b}});
  EXPECT_EQ(status["job"]["attempts"], 1);
  // His manifest names him, his own job and his own times; nothing of alice's.
  json fetch = bob.request({{"type", "fetch"}, {"job_id", b}, {"file", "manifest.json"}});
  ASSERT_TRUE(fetch["ok"]) << fetch.dump();
  const std::string manifest = fetch["__binary"];
  EXPECT_EQ(manifest.find("alice"), std::string::npos) << manifest;
  EXPECT_EQ(manifest.find(a), std::string::npos) << manifest;
  EXPECT_EQ(json::parse(manifest)["user"], "bob");
  EXPECT_EQ(json::parse(manifest)["job_id"], b);

  // Alice's own resubmit is a cache hit, as before.
  json again = alice.request({{"type", "submit"}, {"idempotency_key", "a2"}, {"config", tinySphere(11)}});
  ASSERT_TRUE(again["ok"]);
  EXPECT_EQ(again["job"]["state"], "COMPLETED");
  EXPECT_EQ(again["job"]["attempts"], 0);
}

}  // namespace
}  // namespace runout::testing
