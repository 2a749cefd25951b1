// Which CURVE keys a client connection uses (client/keys.h): flags before environment before the default
// files, "none" for a plain connection, and the errors a user sees.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <filesystem>

#include "client/keys.h"

namespace runout::client {
namespace {

class Keys : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/runout-keys-XXXXXX";
    dir_ = ::mkdtemp(tmpl);
    sources_.default_key_path = dir_ + "/key.json";
    sources_.default_server_pub_path = dir_ + "/server.pub";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
  KeySources sources_;
};

TEST_F(Keys, PlainWithoutAServerKey) {
  auto r = resolveCurveKeys(sources_);
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_FALSE(r->has_value());
}

TEST_F(Keys, ServerKeyNeedsAClientKeypair) {
  auto server = generateKeyFile(dir_ + "/server_key.json");
  ASSERT_TRUE(server.ok()) << server.error().describe();
  sources_.server_key_flag = server->public_key;  // Z85 text
  auto missing = resolveCurveKeys(sources_);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("runout keygen"), std::string::npos) << missing.error().message;

  auto mine = generateKeyFile(sources_.default_key_path);
  ASSERT_TRUE(mine.ok());
  struct stat st {};
  ASSERT_EQ(::stat(sources_.default_key_path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_FALSE(generateKeyFile(sources_.default_key_path).ok());  // never overwritten
  auto keys = resolveCurveKeys(sources_);
  ASSERT_TRUE(keys.ok()) << keys.error().describe();
  ASSERT_TRUE(keys->has_value());
  EXPECT_EQ((*keys)->server_public, server->public_key);
  EXPECT_EQ((*keys)->public_key, mine->public_key);
  EXPECT_EQ((*keys)->secret_key, *mine->secret_key);

  // A keypair readable by others is refused.
  ::chmod(sources_.default_key_path.c_str(), 0640);
  auto open = resolveCurveKeys(sources_);
  ASSERT_FALSE(open.ok());
  EXPECT_NE(open.error().message.find("chmod 600"), std::string::npos) << open.error().message;
}

TEST_F(Keys, OrderFlagEnvDefaultAndNone) {
  auto server = generateKeyFile(dir_ + "/server_key.json");
  auto other = generateKeyFile(dir_ + "/other_key.json");
  ASSERT_TRUE(server.ok() && other.ok());
  ASSERT_TRUE(
      proto::writeKeyFile(sources_.default_server_pub_path, {server->public_key, std::nullopt}, false).ok());
  ASSERT_TRUE(generateKeyFile(sources_.default_key_path).ok());
  // The default server.pub file alone turns CURVE on.
  auto by_default = resolveCurveKeys(sources_);
  ASSERT_TRUE(by_default.ok() && by_default->has_value())
      << (by_default.ok() ? "" : by_default.error().describe());
  EXPECT_EQ((*by_default)->server_public, server->public_key);
  // The environment beats the file, the flag beats both; the --key flag picks the keypair.
  const std::string env_key = other->public_key;
  sources_.server_key_env = env_key.c_str();
  EXPECT_EQ((*resolveCurveKeys(sources_))->server_public, other->public_key);
  sources_.server_key_flag = dir_ + "/server.pub";
  EXPECT_EQ((*resolveCurveKeys(sources_))->server_public, server->public_key);
  sources_.key_flag = dir_ + "/other_key.json";
  EXPECT_EQ((*resolveCurveKeys(sources_))->public_key, other->public_key);
  // "none": a plain connection although server.pub exists.
  sources_.server_key_flag = "none";
  auto plain = resolveCurveKeys(sources_);
  ASSERT_TRUE(plain.ok());
  EXPECT_FALSE(plain->has_value());
  // Neither a key nor a readable file: an error naming where it came from.
  sources_.server_key_flag = dir_ + "/nope.pub";
  auto bad = resolveCurveKeys(sources_);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("--server-key"), std::string::npos) << bad.error().message;
}

}  // namespace
}  // namespace runout::client
