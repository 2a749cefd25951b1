// Unit tests of the CLI's pure helpers: defaults, --axis and --state parsing, ids, exit-code mapping.
#include <gtest/gtest.h>

#include <set>

#include "client/args.h"
#include "client/exit_codes.h"
#include "client/options.h"

namespace runout::client {
namespace {

TEST(ResolveServer, FlagThenEnvironmentThenDefault) {
  EXPECT_EQ(resolveServer("tcp://a:1", "tcp://b:2"), "tcp://a:1");
  EXPECT_EQ(resolveServer("", "tcp://b:2"), "tcp://b:2");
  EXPECT_EQ(resolveServer("", ""), kDefaultServer);
  EXPECT_EQ(resolveServer("", nullptr), "tcp://127.0.0.1:5555");
}

TEST(ResolveUser, FlagWinsAndDefaultIsNeverEmpty) {
  EXPECT_EQ(resolveUser("alice"), "alice");
  EXPECT_FALSE(resolveUser("").empty());
}

TEST(ParseAxis, NumbersStringsAndJson) {
  auto a = parseAxis("mu_p=0.2,0.4");
  ASSERT_TRUE(a) << a.error().describe();
  EXPECT_EQ(a->first, "mu_p");
  ASSERT_EQ(a->second.size(), 2u);
  EXPECT_TRUE(a->second[0].is_number());
  EXPECT_DOUBLE_EQ(a->second[1].get<double>(), 0.4);

  auto g = parseAxis("grain_model=sphere,voronoi");
  ASSERT_TRUE(g);
  EXPECT_EQ(g->second[0], "sphere");
  EXPECT_EQ(g->second[1], "voronoi");

  auto i = parseAxis("R_i_over_d=5");
  ASSERT_TRUE(i);
  EXPECT_TRUE(i->second[0].is_number_integer());
}

TEST(ParseAxis, RejectsMalformed) {
  auto no_eq = parseAxis("mu_p");
  ASSERT_FALSE(no_eq);
  EXPECT_EQ(no_eq.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(no_eq.error().path, "/grid");
  EXPECT_FALSE(parseAxis("=1,2"));
  auto empty = parseAxis("mu_p=");
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().path, "/grid/mu_p");
  auto hole = parseAxis("mu_p=0.1,,0.2");
  ASSERT_FALSE(hole);
  EXPECT_EQ(hole.error().path, "/grid/mu_p");
}

TEST(GridFromJson, ArraysOnly) {
  auto g = gridFromJson(nlohmann::json::parse(R"({"mu_p": [0.2, 0.4], "alpha": [1]})"));
  ASSERT_TRUE(g);
  EXPECT_EQ(g->size(), 2u);
  EXPECT_EQ(g->at("mu_p").size(), 2u);
  auto bad = gridFromJson(nlohmann::json::parse(R"({"mu_p": 0.2})"));
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kWrongType);
  EXPECT_EQ(bad.error().path, "/grid/mu_p");
  EXPECT_FALSE(gridFromJson(nlohmann::json::array()));
}

TEST(ParseStates, CaseInsensitiveAndNamesTheAllowedOnes) {
  auto s = parseStates({"pending", "RUNNING", "Completed"});
  ASSERT_TRUE(s);
  EXPECT_EQ(*s, (std::vector<proto::JobState>{proto::JobState::kPending, proto::JobState::kRunning,
                                              proto::JobState::kCompleted}));
  auto bad = parseStates({"RUNNING", "DONE"});
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().path, "/states/1");
  EXPECT_NE(bad.error().message.find("CANCELLED"), std::string::npos);
}

TEST(Ids, IdempotencyKeysAreUniqueTokens) {
  std::set<std::string> keys;
  for (int i = 0; i < 100; ++i) {
    const std::string k = makeIdempotencyKey("alice");
    EXPECT_LE(k.size(), 128u);
    EXPECT_EQ(k.rfind("alice-", 0), 0u) << k;
    for (char c : k) EXPECT_TRUE(c > ' ' && c < 127) << k;
    keys.insert(k);
  }
  EXPECT_EQ(keys.size(), 100u);
  EXPECT_LE(makeIdempotencyKey(std::string(200, 'u')).size(), 128u);
  EXPECT_EQ(makeIdempotencyKey("a b").find(' '), std::string::npos);
}

TEST(Ids, RequestIdsCount) {
  RequestIds ids;
  const std::string a = ids.next();
  const std::string b = ids.next();
  EXPECT_NE(a, b);
  EXPECT_EQ(a.substr(0, a.size() - 1), b.substr(0, b.size() - 1));
  EXPECT_EQ(a.back(), '1');
  EXPECT_EQ(b.back(), '2');
}

TEST(ExitCodes, MapServerErrors) {
  EXPECT_EQ(exitCodeFor(ErrorCode::kNotFound, "/job_id"), ExitCode::kNotFound);
  EXPECT_EQ(exitCodeFor(ErrorCode::kForbidden, "/job_id"), ExitCode::kNotFound);
  EXPECT_EQ(exitCodeFor(ErrorCode::kOutOfRange, "/config/mu_p"), ExitCode::kInvalidConfig);
  EXPECT_EQ(exitCodeFor(ErrorCode::kUnknownField, "/grid/mu_pp"), ExitCode::kInvalidConfig);
  EXPECT_EQ(exitCodeFor(ErrorCode::kLimitExceeded, "/base/max_grains"), ExitCode::kInvalidConfig);
  EXPECT_EQ(exitCodeFor(ErrorCode::kInvalidArgument, "/job_id"), ExitCode::kUsage);
  EXPECT_EQ(exitCodeFor(ErrorCode::kConflict, "/job_id"), ExitCode::kConflict);
  EXPECT_EQ(exitCodeFor(ErrorCode::kUnavailable, ""), ExitCode::kUnreachable);
  EXPECT_EQ(exitCodeFor(ErrorCode::kIo, ""), ExitCode::kIo);
  EXPECT_EQ(exitCodeFor(ErrorCode::kInternal, ""), ExitCode::kInternal);
  EXPECT_EQ(toInt(ExitCode::kWatchTimeout), 9);
}

}  // namespace
}  // namespace runout::client
