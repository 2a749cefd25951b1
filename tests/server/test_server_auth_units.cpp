// The pure parts of runoutd's authentication: the users file, the key files, serving a request as its
// authenticated caller (handleAs), which endpoints count as this machine only, and worker secrets.
// No sockets; a JobStore in a temporary folder.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>

#include "proto/key_file.h"
#include "server/runoutd/authorize.h"
#include "server/runoutd/options.h"
#include "server/runoutd/users_file.h"
#include "server/runoutd/worker_auth.h"
#include "test_server_harness.h"

namespace runout::testing {
namespace {

using runoutd::Role;
using runoutd::UsersTable;

// Two valid Z85 keys (zmq_curve_keypair output format).
const std::string kKeyA = "Yne@$w-vo<fVvi]a<NY6T1ed:M$fCG*[IaLV{hID";
const std::string kKeyB = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7";

json usersDoc(json users) { return {{"schema", "runout.users/1"}, {"users", std::move(users)}}; }

TEST(UsersFile, ParsesKeysUsersAndRoles) {
  auto t = UsersTable::parse(usersDoc({{{"name", "alice"}, {"public_key", kKeyA}, {"role", "user"}},
                                       {{"name", "carol"}, {"public_key", kKeyB}, {"role", "admin"}}})
                                 .dump());
  ASSERT_TRUE(t.ok()) << t.error().describe();
  ASSERT_NE(t->byKey(kKeyA), nullptr);
  EXPECT_EQ(t->byKey(kKeyA)->name, "alice");
  EXPECT_EQ(t->roleOf("alice"), Role::kUser);
  EXPECT_EQ(t->roleOf("carol"), Role::kAdmin);
  EXPECT_EQ(t->roleOf("bob"), std::nullopt);
  EXPECT_EQ(t->byKey(std::string(40, '0')), nullptr);
}

TEST(UsersFile, RejectsBadEntriesNamingThePath) {
  auto path = [](const json& doc) {
    auto t = UsersTable::parse(doc.dump());
    return t.ok() ? std::string("ok") : t.error().path;
  };
  EXPECT_EQ(path(json{{"users", json::array()}}), "/schema");
  EXPECT_EQ(path(usersDoc({{{"name", "alice"}, {"public_key", "short"}}})), "/users/0/public_key");
  EXPECT_EQ(path(usersDoc({{{"name", "-x"}, {"public_key", kKeyA}}})), "/users/0/name");
  EXPECT_EQ(path(usersDoc({{{"name", "a"}, {"public_key", kKeyA}, {"role", "root"}}})), "/users/0/role");
  EXPECT_EQ(path(usersDoc({{{"name", "a"}, {"public_key", kKeyA}, {"rol", "user"}}})), "/users/0/rol");
  EXPECT_EQ(path(usersDoc({{{"name", "a"}, {"public_key", kKeyA}}, {{"name", "b"}, {"public_key", kKeyA}}})),
            "/users/1/public_key");
  // A missing role is the least privilege.
  auto t = UsersTable::parse(usersDoc({{{"name", "a"}, {"public_key", kKeyA}}}).dump());
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->roleOf("a"), Role::kUser);
}

TEST(KeyFiles, WriteReadAndRefuseOpenPermissions) {
  TempDir dir;
  const std::string path = dir.path() + "/sub/key.json";
  ASSERT_TRUE(proto::writeKeyFile(path, {kKeyA, kKeyB}, false).ok());
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  auto read = proto::readKeyFile(path, proto::KeyNeed::kSecret);
  ASSERT_TRUE(read.ok()) << read.error().describe();
  EXPECT_EQ(read->public_key, kKeyA);
  EXPECT_EQ(read->secret_key, kKeyB);
  // Never overwritten by accident.
  EXPECT_FALSE(proto::writeKeyFile(path, {kKeyB, kKeyA}, false).ok());
  // Readable by others: refused, with the fix in the message.
  ::chmod(path.c_str(), 0644);
  auto open = proto::readKeyFile(path, proto::KeyNeed::kSecret);
  ASSERT_FALSE(open.ok());
  EXPECT_NE(open.error().message.find("chmod 600"), std::string::npos) << open.error().message;
  // A symlink to a key file is not followed.
  ::chmod(path.c_str(), 0600);
  std::filesystem::create_symlink(path, dir.path() + "/link.json");
  EXPECT_FALSE(proto::readKeyFile(dir.path() + "/link.json", proto::KeyNeed::kSecret).ok());
  // A public key file is 0644 and has no secret.
  const std::string pub = dir.path() + "/server.pub";
  ASSERT_TRUE(proto::writeKeyFile(pub, {kKeyA, std::nullopt}, false).ok());
  ASSERT_EQ(::stat(pub.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  EXPECT_TRUE(proto::readKeyFile(pub, proto::KeyNeed::kPublicOnly).ok());
  EXPECT_FALSE(proto::readKeyFile(pub, proto::KeyNeed::kSecret).ok());
  // The Z85 check: 40 characters of the alphabet, each group below 2^32.
  EXPECT_TRUE(proto::isZ85Key(kKeyA));
  EXPECT_FALSE(proto::isZ85Key(kKeyA.substr(1)));
  EXPECT_FALSE(proto::isZ85Key(std::string(40, '#')));  // 84 * (85^4 + ... ) > 2^32
  EXPECT_FALSE(proto::isZ85Key(std::string(39, 'a') + "\""));
}

TEST(LocalOnlyEndpoint, LoopbackIpcAndInprocOnly) {
  using runoutd::isLocalOnlyEndpoint;
  EXPECT_TRUE(isLocalOnlyEndpoint("tcp://127.0.0.1:5555"));
  EXPECT_TRUE(isLocalOnlyEndpoint("tcp://127.1.2.3:0"));
  EXPECT_TRUE(isLocalOnlyEndpoint("tcp://localhost:5555"));
  EXPECT_TRUE(isLocalOnlyEndpoint("tcp://[::1]:5555"));
  EXPECT_TRUE(isLocalOnlyEndpoint("ipc:///tmp/runout.sock"));
  EXPECT_FALSE(isLocalOnlyEndpoint("tcp://0.0.0.0:5555"));
  EXPECT_FALSE(isLocalOnlyEndpoint("tcp://*:5555"));
  EXPECT_FALSE(isLocalOnlyEndpoint("tcp://127.0.0.1.evil.org:5555"));
  EXPECT_FALSE(isLocalOnlyEndpoint("tcp://eth0:5555"));
  EXPECT_FALSE(isLocalOnlyEndpoint("tcp://10.0.0.1:5555"));
  auto parsed = runoutd::parseOptions({"runoutd", "--bind", "tcp://0.0.0.0:5555"});
  EXPECT_FALSE(parsed.ok());
  EXPECT_TRUE(runoutd::parseOptions({"runoutd", "--bind", "tcp://0.0.0.0:5555", "--insecure"}).ok());
  EXPECT_TRUE(runoutd::parseOptions({"runoutd", "--bind", "tcp://0.0.0.0:5555", "--users", "u.json"}).ok());
}

TEST(WorkerSecret, RandomAndComparedWhole) {
  auto a = runoutd::newWorkerSecret();
  auto b = runoutd::newWorkerSecret();
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->size(), 64u);
  EXPECT_NE(*a, *b);
  EXPECT_TRUE(runoutd::secretsEqual(*a, *a));
  EXPECT_FALSE(runoutd::secretsEqual(*a, *b));
  EXPECT_FALSE(runoutd::secretsEqual(*a, a->substr(0, 63)));
  EXPECT_FALSE(runoutd::secretsEqual("", ""));  // an absent token never matches
}

class HandleAs : public ::testing::Test {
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
  json call(json body, const std::optional<runoutd::Caller>& caller) {
    if (!body.contains("request_id")) body["request_id"] = "t";
    return proto::encodeReply(runoutd::handleAs(*handler_, proto::encodeEnvelope(body), caller).reply);
  }
  TempDir dir_;
  std::optional<store::JobStore> store_;
  runoutd::JobBook book_;
  std::optional<runoutd::RequestHandler> handler_;
};

TEST_F(HandleAs, ServesTheKeysUserAndLetsAdminsActForOthers) {
  const runoutd::Caller alice{"alice", Role::kUser}, carol{"carol", Role::kAdmin};
  json submit = call(
      {{"type", "submit"}, {"user", "alice"}, {"idempotency_key", "k"}, {"config", tinySphere(1)}}, alice);
  ASSERT_TRUE(submit["ok"]) << submit.dump();
  const std::string id = submit["job"]["job_id"];
  json as_bob = call({{"type", "status"}, {"user", "bob"}, {"job_id", id}}, alice);
  EXPECT_EQ(as_bob["error"]["code"], "forbidden");
  EXPECT_EQ(as_bob["error"]["path"], "/user");
  // Unauthenticated mode (no users file): the user field is trusted, as before.
  EXPECT_TRUE(call({{"type", "ping"}, {"user", "bob"}}, std::nullopt)["ok"]);
  // A caller whose key was removed from the file: forbidden.
  json gone = call({{"type", "ping"}, {"user", "alice"}}, runoutd::Caller{"alice", std::nullopt});
  EXPECT_EQ(gone["error"]["code"], "forbidden");
  // An admin acts as alice, and lists alice's jobs.
  EXPECT_TRUE(call({{"type", "status"}, {"user", "alice"}, {"job_id", id}}, carol)["ok"]);
  json listed = call({{"type", "list"}, {"user", "carol"}, {"owner", "alice"}}, carol);
  ASSERT_TRUE(listed["ok"]) << listed.dump();
  EXPECT_EQ(listed["jobs"].size(), 1u);
  // A user cannot list another owner.
  EXPECT_EQ(call({{"type", "list"}, {"user", "alice"}, {"owner", "carol"}}, alice)["error"]["code"],
            "forbidden");
  // A message that does not decode gets the decoder's error, not forbidden.
  json bad = proto::encodeReply(runoutd::handleAs(*handler_, {"RUNOUT01", "{"}, alice).reply);
  EXPECT_EQ(bad["error"]["code"], "parse_error");
}

}  // namespace
}  // namespace runout::testing
