// Tests of the wire contract: the envelope (framing, signature, size limit, JSON checks), the request and
// reply codecs (a round trip per message, one test per error class, each checking the code AND the JSON
// path), job states and timestamps, sweep expansion (count, order, failing points), and the agreement
// of proto/PROTOCOL.md's examples and proto/schemas/ with the code.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "proto/envelope.h"
#include "proto/messages.h"

namespace runout::proto {
namespace {

// ---------------------------------------------------------------------------------------------------
// Helpers

template <class T>
void expectError(const Result<T>& r, ErrorCode code, const std::string& path) {
  ASSERT_FALSE(r.ok()) << "decoded unexpectedly";
  EXPECT_EQ(errorCodeName(r.error().code), errorCodeName(code)) << r.error().describe();
  EXPECT_EQ(r.error().path, path) << r.error().describe();
}

Json parse(const std::string& text) { return Json::parse(text); }

/// A request body from JSON text with the common fields filled in unless the text gives them.
Json requestBody(const std::string& type, const std::string& fields_json = "{}") {
  Json j = parse(fields_json);
  if (!j.contains("type")) j["type"] = type;
  if (!j.contains("request_id")) j["request_id"] = "r-1";
  if (!j.contains("user")) j["user"] = "alice";
  return j;
}

Result<Request> decodeText(const std::string& type, const std::string& fields_json) {
  return decodeRequest(requestBody(type, fields_json));
}

ColumnConfig exampleConfig() {
  Result<ColumnConfig> c = decodeColumnConfig(
      R"({"grain_model": "voronoi", "d_m": 0.002, "R_i_over_d": 5, "alpha": 2, "mu_p": 0.3, "seed": 7})");
  EXPECT_TRUE(c.ok());
  return c.ok() ? *c : ColumnConfig{};
}

/// A Progress without a phase (the fields every record has).
Progress progressOf(double fraction, double time_s, double kinetic_energy_J, double eta_s) {
  Progress p;
  p.fraction = fraction;
  p.time_s = time_s;
  p.kinetic_energy_J = kinetic_energy_J;
  p.eta_s = eta_s;
  return p;
}

JobStatus exampleJob() {
  JobStatus j;
  j.job_id = "j-000042";
  j.user = "alice";
  j.state = JobState::kRunning;
  j.sweep_id = "s-000007";
  j.sweep_point = Json{{"R_i_over_d", 5}, {"alpha", 2}};
  j.created_at_ms = 1797180235123;
  j.started_at_ms = 1797180236000;
  j.attempts = 1;
  j.seq = 12;
  j.progress = progressOf(0.25, 0.125, 3.5e-4, 42.0);
  return j;
}

/// One fully populated request of each type (every optional field set), in RequestType order.
std::vector<Request> exampleRequests() {
  SweepRequest sweep;
  sweep.base = parse(R"({"grain_model": "voronoi", "d_m": 0.002, "alpha": 2})");
  sweep.grid = {{"R_i_over_d", {5, 10}}, {"mu_p", {0.2, 0.4}}};
  sweep.idempotency_key = "k-sweep-1";
  ListRequest list;
  list.states = {JobState::kPending, JobState::kRunning};
  list.sweep_id = "s-000007";
  list.owner = "alice";
  list.limit = 50;
  list.cursor = "c-123";
  return {
      Request{"r-1", "alice", HelloRequest{1, "runout-cli 0.1.0"}},
      Request{"r-2", "alice", SubmitRequest{exampleConfig(), "k-1"}},
      Request{"r-3", "alice", sweep},
      Request{"r-4", "alice", StatusRequest{"j-000042"}},
      Request{"r-5", "alice", list},
      Request{"r-6", "alice", WatchRequest{"j-000042"}},
      Request{"r-7", "alice", CancelRequest{"j-000042", std::nullopt}},
      Request{"r-8", "alice", ResultRequest{"j-000042"}},
      Request{"r-9", "alice", FetchRequest{"j-000042", "grains.csv", 1024, 65536}},
      Request{"r-10", "alice", PingRequest{}},
  };
}

/// One fully populated reply of each kind: the ten request types, an event, an error.
std::vector<Reply> exampleReplies() {
  JobStatus done = exampleJob();
  done.state = JobState::kFailed;
  done.finished_at_ms = 1797180300000;
  done.error = "numerical: NaN in grain velocities at t = 0.31 s";
  done.sweep_id.reset();
  done.sweep_point = nullptr;
  done.progress.eta_s.reset();
  ProgressEvent event{"j-000042",         13,
                      1797180237500,      EventKind::kProgress,
                      JobState::kRunning, progressOf(0.3, 0.15, 2e-4, 30.0),
                      std::nullopt};
  return {
      Reply{"r-1", HelloReply{1, "runoutd 0.1.0", "alice", ServerLimits{}}},
      Reply{"r-2", SubmitReply{exampleJob(), true}},
      Reply{"r-3",
            SweepReply{"s-000007", {{"j-1", Json{{"mu_p", 0.2}}}, {"j-2", Json{{"mu_p", 0.4}}}}, false}},
      Reply{"r-4", StatusReply{done}},
      Reply{"r-5", ListReply{{exampleJob(), done}, "c-124"}},
      Reply{"r-6", WatchReply{exampleJob()}},
      Reply{"r-7", CancelReply{{done}}},
      Reply{"r-8", ResultReply{"j-000042",
                               Json{{"runout_m", 0.031}, {"status", "completed"}},
                               {{"summary.json", 812}, {"grains.csv", 70321}}}},
      Reply{"r-9", FetchReply{"j-000042", "grains.csv", 1024, 1030, true, std::string("ab\0cd\xff", 6)}},
      Reply{"r-10", PingReply{1797180235123}},
      Reply{"r-6", event},
      errorReply("r-11", Error{ErrorCode::kNotFound, "no job j-999", "/job_id"}),
  };
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::set<std::string> keysOf(const Json& obj) {
  std::set<std::string> keys;
  for (const auto& item : obj.items()) keys.insert(item.key());
  return keys;
}

// ---------------------------------------------------------------------------------------------------
// Envelope

TEST(Envelope, RoundTripKeepsBodyAndBinaryFrames) {
  const Json body{{"type", "ping"}, {"n", 1}};
  const Frames frames = encodeEnvelope(body, {std::string("\0\1\2", 3), ""});
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0], "RUNOUT01");
  Result<Envelope> env = decodeEnvelope(frames);
  ASSERT_TRUE(env.ok()) << env.error().describe();
  EXPECT_EQ(env->body, body);
  ASSERT_EQ(env->binary.size(), 2u);
  EXPECT_EQ(env->binary[0], std::string("\0\1\2", 3));
  EXPECT_EQ(env->binary[1], "");
}

TEST(Envelope, MissingSignature) {
  expectError(decodeEnvelope({}), ErrorCode::kBadEnvelope, "");
  // The JSON frame alone, as a client that forgot the signature sends it.
  expectError(decodeEnvelope({R"({"type": "ping"})"}), ErrorCode::kBadEnvelope, "");
}

TEST(Envelope, WrongSignature) {
  expectError(decodeEnvelope({"DEMQC1", "{}"}), ErrorCode::kBadEnvelope, "");
  expectError(decodeEnvelope({"runout01", "{}"}), ErrorCode::kBadEnvelope, "");
  expectError(decodeEnvelope({std::string("RUNOUT01\0", 9), "{}"}), ErrorCode::kBadEnvelope, "");
  // Another major version is told apart from garbage.
  Result<Envelope> r = decodeEnvelope({"RUNOUT02", "{}"});
  expectError(r, ErrorCode::kVersionMismatch, "");
  EXPECT_NE(r.error().message.find("RUNOUT02"), std::string::npos) << r.error().message;
}

TEST(Envelope, NoJsonFrame) { expectError(decodeEnvelope({"RUNOUT01"}), ErrorCode::kBadEnvelope, ""); }

TEST(Envelope, NonJsonIsAParseError) {
  Result<Envelope> r = decodeEnvelope({"RUNOUT01", R"({"type": "ping",})"});
  expectError(r, ErrorCode::kParseError, "");
  EXPECT_NE(r.error().message.find("byte"), std::string::npos) << r.error().message;
  expectError(decodeEnvelope({"RUNOUT01", ""}), ErrorCode::kParseError, "");
  expectError(decodeEnvelope({"RUNOUT01", "{\"a\": \"\xff\"}"}), ErrorCode::kParseError, "");  // not UTF-8
}

TEST(Envelope, BodyMustBeAnObject) {
  expectError(decodeEnvelope({"RUNOUT01", "[1, 2]"}), ErrorCode::kWrongType, "");
  expectError(decodeEnvelope({"RUNOUT01", "\"ping\""}), ErrorCode::kWrongType, "");
}

TEST(Envelope, SizeLimitCountsEveryFrame) {
  const Frames frames = encodeEnvelope(Json{{"pad", std::string(100, 'x')}}, {std::string(50, 'b')});
  std::size_t total = 0;
  for (const std::string& f : frames) total += f.size();
  EXPECT_TRUE(decodeEnvelope(frames, total).ok());  // at the limit: fine
  Result<Envelope> r = decodeEnvelope(frames, total - 1);
  expectError(r, ErrorCode::kLimitExceeded, "");
  EXPECT_NE(r.error().message.find(std::to_string(total)), std::string::npos) << r.error().message;
}

TEST(Envelope, DuplicateKeyAnywhereNamesItsPath) {
  expectError(decodeEnvelope({"RUNOUT01", R"({"a": 1, "a": 2})"}), ErrorCode::kInvalidArgument, "/a");
  expectError(decodeEnvelope({"RUNOUT01", R"({"c": {"mu_p": 0.1, "mu_p": 0.5}})"}),
              ErrorCode::kInvalidArgument, "/c/mu_p");
  expectError(decodeEnvelope({"RUNOUT01", R"({"x": [{"k": 1}, [3], {"k": 1, "k": 2}]})"}),
              ErrorCode::kInvalidArgument, "/x/2/k");
  // The same key in sibling objects is no duplicate.
  EXPECT_TRUE(decodeEnvelope({"RUNOUT01", R"({"x": [{"k": 1}, {"k": 2}], "k": 3})"}).ok());
}

TEST(Envelope, NumberBeyondDoubleRangeNamesItsPath) {
  expectError(decodeEnvelope({"RUNOUT01", R"({"a": [1, 1e400]})"}), ErrorCode::kWrongType, "/a/1");
}

TEST(Envelope, NestingDepthIsLimited) {
  auto nested = [](std::size_t depth) {
    return std::string("{\"a\": ") + std::string(depth - 1, '[') + std::string(depth - 1, ']') + "}";
  };
  EXPECT_TRUE(decodeEnvelope({"RUNOUT01", nested(kMaxJsonDepth)}).ok());
  Result<Envelope> r = decodeEnvelope({"RUNOUT01", nested(kMaxJsonDepth + 1)});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kLimitExceeded) << r.error().describe();
}

TEST(Envelope, EncodeReplacesInvalidUtf8) {
  const Frames frames = encodeEnvelope(Json{{"error", std::string("bad \xff byte")}});
  Result<Envelope> env = decodeEnvelope(frames);
  ASSERT_TRUE(env.ok()) << env.error().describe();
  EXPECT_EQ(env->body["error"], "bad \xEF\xBF\xBD byte");
}

// ---------------------------------------------------------------------------------------------------
// Requests: round trips

TEST(Requests, EveryTypeRoundTrips) {
  const std::vector<Request> requests = exampleRequests();
  ASSERT_EQ(requests.size(), std::variant_size_v<RequestBody>);
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const Request& request = requests[i];
    EXPECT_EQ(static_cast<std::size_t>(request.type()), i);
    const Json body = encodeRequest(request);
    EXPECT_EQ(body["type"], requestTypeName(request.type()));
    Result<Request> back = decodeRequest(body);
    ASSERT_TRUE(back.ok()) << back.error().describe() << "\n" << body.dump();
    EXPECT_EQ(back->type(), request.type());
    EXPECT_EQ(back->request_id, request.request_id);
    EXPECT_EQ(back->user, request.user);
    EXPECT_EQ(encodeRequest(*back), body) << body.dump();
  }
}

TEST(Requests, FieldsSurviveTheRoundTrip) {
  // Spot checks that the comparison of encodings above is not comparing two empty objects.
  Result<Request> fetch = decodeRequest(encodeRequest(exampleRequests()[8]));
  ASSERT_TRUE(fetch.ok());
  const auto& f = std::get<FetchRequest>(fetch->body);
  EXPECT_EQ(f.job_id, "j-000042");
  EXPECT_EQ(f.file, "grains.csv");
  EXPECT_EQ(f.offset, 1024u);
  EXPECT_EQ(f.max_bytes, 65536u);
  Result<Request> submit = decodeRequest(encodeRequest(exampleRequests()[1]));
  ASSERT_TRUE(submit.ok());
  const auto& s = std::get<SubmitRequest>(submit->body);
  EXPECT_EQ(s.config.mu_p, 0.3);
  EXPECT_EQ(s.config.seed, 7u);
  EXPECT_DOUBLE_EQ(s.config.R_i_m, 0.01);
  EXPECT_EQ(s.idempotency_key, "k-1");
  Result<Request> list = decodeRequest(encodeRequest(exampleRequests()[4]));
  ASSERT_TRUE(list.ok());
  const auto& l = std::get<ListRequest>(list->body);
  EXPECT_EQ(l.states, (std::vector<JobState>{JobState::kPending, JobState::kRunning}));
  EXPECT_EQ(l.owner, "alice");
  EXPECT_EQ(l.limit, 50);
}

TEST(Requests, DefaultsOfOptionalFields) {
  Result<Request> fetch = decodeText("fetch", R"({"job_id": "j-1", "file": "summary.json"})");
  ASSERT_TRUE(fetch.ok()) << fetch.error().describe();
  EXPECT_EQ(std::get<FetchRequest>(fetch->body).offset, 0u);
  EXPECT_EQ(std::get<FetchRequest>(fetch->body).max_bytes, kDefaultChunkBytes);
  // null counts as absent for an optional field.
  Result<Request> list = decodeText("list", R"({"sweep_id": null, "limit": null})");
  ASSERT_TRUE(list.ok()) << list.error().describe();
  EXPECT_FALSE(std::get<ListRequest>(list->body).sweep_id);
  EXPECT_EQ(std::get<ListRequest>(list->body).limit, kDefaultListLimit);
  EXPECT_TRUE(std::get<ListRequest>(list->body).states.empty());
}

TEST(Requests, FramesRoundTripAndRejectBinaryFrames) {
  const Request ping{"r-1", "bob", PingRequest{}};
  Frames frames = encodeRequestFrames(ping);
  Result<Request> back = decodeRequestFrames(frames);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->user, "bob");
  frames.push_back("stray");
  expectError(decodeRequestFrames(frames), ErrorCode::kBadEnvelope, "");
}

// ---------------------------------------------------------------------------------------------------
// Requests: errors

TEST(RequestErrors, BodyMustBeAnObject) {
  expectError(decodeRequest(Json::array()), ErrorCode::kWrongType, "");
}

TEST(RequestErrors, UnknownRequestTypeNamesType) {
  Result<Request> r = decodeText("launch", "{}");
  expectError(r, ErrorCode::kUnknownRequest, "/type");
  EXPECT_NE(r.error().message.find("submit"), std::string::npos)
      << r.error().message;                                                    // lists the known ones
  expectError(decodeText("PING", "{}"), ErrorCode::kUnknownRequest, "/type");  // names are case-sensitive
}

TEST(RequestErrors, TypeMissingOrNotAString) {
  Json body = requestBody("ping");
  body.erase("type");
  expectError(decodeRequest(body), ErrorCode::kMissingField, "/type");
  expectError(decodeText("ping", R"({"type": 3})"), ErrorCode::kWrongType, "/type");
}

TEST(RequestErrors, MissingUser) {
  Json body = requestBody("status", R"({"job_id": "j-1"})");
  body.erase("user");
  expectError(decodeRequest(body), ErrorCode::kMissingField, "/user");
  expectError(decodeText("ping", R"({"user": ""})"), ErrorCode::kInvalidArgument, "/user");
  expectError(decodeText("ping", R"({"user": "alice smith"})"), ErrorCode::kInvalidArgument, "/user");
  expectError(decodeText("ping", R"({"user": "-x"})"), ErrorCode::kInvalidArgument, "/user");
  expectError(decodeText("ping", R"({"user": 7})"), ErrorCode::kWrongType, "/user");
  expectError(decodeText("ping", R"({"user": null})"), ErrorCode::kWrongType,
              "/user");  // required: null is no user
}

TEST(RequestErrors, MissingOrBadRequestId) {
  Json body = requestBody("ping");
  body.erase("request_id");
  expectError(decodeRequest(body), ErrorCode::kMissingField, "/request_id");
  expectError(decodeText("ping", R"({"request_id": "has space"})"), ErrorCode::kInvalidArgument,
              "/request_id");
  expectError(decodeText("ping", R"({"request_id": 12})"), ErrorCode::kWrongType, "/request_id");
}

TEST(RequestErrors, UnknownFieldIsNamed) {
  expectError(decodeText("ping", R"({"verbose": true})"), ErrorCode::kUnknownField, "/verbose");
  // A field of another request type is unknown here.
  expectError(decodeText("status", R"({"job_id": "j-1", "file": "x"})"), ErrorCode::kUnknownField, "/file");
}

TEST(RequestErrors, MissingRequiredField) {
  expectError(decodeText("status", "{}"), ErrorCode::kMissingField, "/job_id");
  expectError(decodeText("fetch", R"({"job_id": "j-1"})"), ErrorCode::kMissingField, "/file");
  expectError(decodeText("hello", "{}"), ErrorCode::kMissingField, "/protocol_version");
  expectError(decodeText("submit", R"({"config": {}})"), ErrorCode::kMissingField, "/idempotency_key");
}

TEST(RequestErrors, WrongTypes) {
  expectError(decodeText("status", R"({"job_id": 42})"), ErrorCode::kWrongType, "/job_id");
  expectError(decodeText("fetch", R"({"job_id": "j-1", "file": "a", "offset": "5"})"), ErrorCode::kWrongType,
              "/offset");
  expectError(decodeText("fetch", R"({"job_id": "j-1", "file": "a", "max_bytes": 1.5})"),
              ErrorCode::kWrongType, "/max_bytes");
  expectError(decodeText("submit", R"({"config": "x.json", "idempotency_key": "k"})"), ErrorCode::kWrongType,
              "/config");
  expectError(decodeText("list", R"({"states": "RUNNING"})"), ErrorCode::kWrongType, "/states");
  expectError(decodeText("list", R"({"states": ["RUNNING", 2]})"), ErrorCode::kWrongType, "/states/1");
  expectError(decodeText("sweep", R"({"base": {}, "grid": {"mu_p": 0.2}, "idempotency_key": "k"})"),
              ErrorCode::kWrongType, "/grid/mu_p");
}

TEST(RequestErrors, ValuesOutOfRange) {
  expectError(decodeText("fetch", R"({"job_id": "j-1", "file": "a", "max_bytes": 0})"),
              ErrorCode::kOutOfRange, "/max_bytes");
  expectError(decodeText("fetch", R"({"job_id": "j-1", "file": "a", "max_bytes": 4194305})"),
              ErrorCode::kOutOfRange, "/max_bytes");
  EXPECT_TRUE(decodeText("fetch", R"({"job_id": "j-1", "file": "a", "max_bytes": 4194304})").ok());
  expectError(decodeText("fetch", R"({"job_id": "j-1", "file": "a", "offset": -1})"), ErrorCode::kOutOfRange,
              "/offset");
  expectError(decodeText("list", R"({"limit": 0})"), ErrorCode::kOutOfRange, "/limit");
  expectError(decodeText("list", R"({"limit": 1001})"), ErrorCode::kOutOfRange, "/limit");
  expectError(decodeText("list", R"({"states": ["RUNNING", "DONE"]})"), ErrorCode::kOutOfRange, "/states/1");
  expectError(decodeText("hello", R"({"protocol_version": 0})"), ErrorCode::kOutOfRange, "/protocol_version");
}

TEST(RequestErrors, FileNamesCannotLeaveTheJobFolder) {
  for (const char* name : {"../etc/passwd", "a/b", ".hidden", "", "x\\y"}) {
    Json body = requestBody("fetch", R"({"job_id": "j-1"})");
    body["file"] = name;
    expectError(decodeRequest(body), ErrorCode::kInvalidArgument, "/file");
  }
}

TEST(RequestErrors, SubmitConfigErrorsAreUnderConfig) {
  expectError(decodeText("submit", R"({"idempotency_key": "k", "config":
      {"grain_model": "voronoi", "d_m": 0.002, "R_i_m": 0.01, "H_i_m": 0.02, "mu_p": 3}})"),
              ErrorCode::kOutOfRange, "/config/mu_p");
  expectError(decodeText("submit", R"({"idempotency_key": "k", "config": {"grain_model": "voronoi"}})"),
              ErrorCode::kMissingField, "/config/d_m");
}

TEST(RequestErrors, CancelTakesExactlyOneTarget) {
  expectError(decodeText("cancel", "{}"), ErrorCode::kMissingField, "/job_id");
  expectError(decodeText("cancel", R"({"job_id": "j-1", "sweep_id": "s-1"})"), ErrorCode::kInvalidArgument,
              "/sweep_id");
  Result<Request> r = decodeText("cancel", R"({"sweep_id": "s-1"})");
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(std::get<CancelRequest>(r->body).sweep_id, "s-1");
}

TEST(RequestErrors, ChecksRunInTheDocumentedOrder) {
  // Unknown type wins over everything else; an unknown field over a missing user.
  Json body = parse(R"({"type": "nope", "extra": 1})");
  expectError(decodeRequest(body), ErrorCode::kUnknownRequest, "/type");
  body["type"] = "ping";
  expectError(decodeRequest(body), ErrorCode::kUnknownField, "/extra");
  body.erase("extra");
  expectError(decodeRequest(body), ErrorCode::kMissingField, "/request_id");
  body["request_id"] = "r";
  expectError(decodeRequest(body), ErrorCode::kMissingField, "/user");
}

TEST(RequestErrors, InvalidUtf8InABuiltBodyIsAnErrorNotAThrow) {
  // A Json built in C++ (not parsed) can hold invalid UTF-8; decoding must still return a value.
  Json body = requestBody("submit", R"({"idempotency_key": "k"})");
  body["config"] =
      Json{{"grain_model", std::string("vor\xffnoi")}, {"d_m", 0.002}, {"R_i_m", 0.01}, {"H_i_m", 0.02}};
  Result<Request> r = decodeRequest(body);
  expectError(r, ErrorCode::kOutOfRange, "/config/grain_model");
  Result<std::vector<SweepPoint>> p = expandSweep(body["config"], {{"mu_p", {std::string("\xff")}}});
  expectError(p, ErrorCode::kOutOfRange, "/base/grain_model");
}

TEST(RequestErrors, PeekRequestIdForErrorReplies) {
  EXPECT_EQ(peekRequestId(parse(R"({"type": "nope", "request_id": "r-9"})")), "r-9");
  EXPECT_EQ(peekRequestId(parse(R"({"request_id": 9})")), "");
  EXPECT_EQ(peekRequestId(parse(R"({"request_id": "with space"})")), "");
  EXPECT_EQ(peekRequestId(Json::array()), "");
}

// ---------------------------------------------------------------------------------------------------
// Replies

TEST(Replies, EveryKindRoundTripsThroughFrames) {
  const std::vector<Reply> replies = exampleReplies();
  ASSERT_EQ(replies.size(), std::variant_size_v<ReplyBody>);
  for (std::size_t i = 0; i < replies.size(); ++i) {
    const Reply& reply = replies[i];
    EXPECT_EQ(reply.body.index(), i);
    const Frames frames = encodeReplyFrames(reply);
    Result<Reply> back = decodeReplyFrames(frames);
    ASSERT_TRUE(back.ok()) << back.error().describe() << "\n" << frames[1];
    EXPECT_EQ(back->body.index(), reply.body.index()) << frames[1];
    EXPECT_EQ(back->request_id, reply.request_id);
    EXPECT_EQ(back->ok(), reply.ok());
    EXPECT_EQ(encodeReplyFrames(*back), frames) << frames[1];
  }
}

TEST(Replies, TypeAndOkOnTheWire) {
  const std::vector<Reply> replies = exampleReplies();
  EXPECT_EQ(encodeReply(replies[1])["type"], "submit");
  EXPECT_EQ(encodeReply(replies[1])["ok"], true);
  EXPECT_EQ(encodeReply(replies[10])["type"], "event");
  const Json error = encodeReply(replies[11]);
  EXPECT_EQ(error["type"], "error");
  EXPECT_EQ(error["ok"], false);
  EXPECT_EQ(error["error"]["code"], "not_found");
  EXPECT_EQ(error["error"]["path"], "/job_id");
}

TEST(Replies, JobStatusFieldsSurvive) {
  Result<Reply> back = decodeReply(encodeReply(exampleReplies()[3]));
  ASSERT_TRUE(back.ok());
  const JobStatus& job = std::get<StatusReply>(back->body).job;
  EXPECT_EQ(job.state, JobState::kFailed);
  EXPECT_EQ(job.created_at_ms, 1797180235123);
  EXPECT_EQ(job.finished_at_ms, 1797180300000);
  EXPECT_EQ(job.error, "numerical: NaN in grain velocities at t = 0.31 s");
  EXPECT_FALSE(job.sweep_id);
  EXPECT_FALSE(job.progress.eta_s);
  EXPECT_EQ(job.seq, 12u);
  EXPECT_EQ(encodeJobStatus(job)["created_at"], "2026-12-13T16:43:55.123Z");
}

TEST(Replies, ProgressPhaseFieldsAreAdditive) {
  // Without a phase the progress object has exactly the four fields of before (old clients unchanged).
  Progress plain;
  plain.fraction = 0.5;
  JobStatus job = std::get<StatusReply>(exampleReplies()[3].body).job;
  job.progress = plain;
  EXPECT_EQ(keysOf(encodeJobStatus(job)["progress"]),
            (std::set<std::string>{"eta_s", "fraction", "kinetic_energy_J", "time_s"}));
  // With one, all five phase fields travel and come back.
  Progress p = plain;
  p.phase = "settling";
  p.phase_fraction = 0.35;
  p.phase_eta_s = 12.5;
  p.phase_time_s = 0.105;
  p.phase_estimate = "steps";
  job.progress = p;
  const Json body = encodeJobStatus(job);
  EXPECT_EQ(body["progress"]["phase"], "settling");
  Result<JobStatus> back = decodeJobStatus(body, "/job");
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->progress.phase, "settling");
  EXPECT_EQ(back->progress.phase_fraction, 0.35);
  EXPECT_EQ(back->progress.phase_eta_s, 12.5);
  EXPECT_EQ(back->progress.phase_time_s, 0.105);
  EXPECT_EQ(back->progress.phase_estimate, "steps");
  // An unknown phase fraction is null, not absent; a fraction past 1 is out_of_range at its path.
  job.progress.phase_fraction.reset();
  EXPECT_TRUE(encodeJobStatus(job)["progress"]["phase_fraction"].is_null());
  Json bad = body;
  bad["progress"]["phase_fraction"] = 1.5;
  Result<JobStatus> r = decodeJobStatus(bad, "/job");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kOutOfRange);
  EXPECT_EQ(r.error().path, "/job/progress/phase_fraction");
}

TEST(Replies, FetchChunkTravelsInTheBinaryFrame) {
  const Reply reply = exampleReplies()[8];
  const Frames frames = encodeReplyFrames(reply);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[2], std::string("ab\0cd\xff", 6));
  const Json body = Json::parse(frames[1]);
  EXPECT_EQ(body["size_bytes"], 6);
  EXPECT_FALSE(body.contains("chunk"));
  Result<Reply> back = decodeReplyFrames(frames);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(std::get<FetchReply>(back->body).chunk, std::string("ab\0cd\xff", 6));
}

TEST(Replies, FetchChunkMustMatchItsDescription) {
  const Json body = encodeReply(exampleReplies()[8]);  // offset 1024, 6 bytes, total 1030, eof
  expectError(decodeReply(body, {}), ErrorCode::kBadEnvelope, "");
  expectError(decodeReply(body, {"abc"}), ErrorCode::kInvalidArgument, "/size_bytes");
  Json not_eof = body;
  not_eof["eof"] = false;
  expectError(decodeReply(not_eof, {"abcdef"}), ErrorCode::kInvalidArgument, "/eof");
  Json past_end = body;
  past_end["total_bytes"] = 1027;
  expectError(decodeReply(past_end, {"abcdef"}), ErrorCode::kOutOfRange, "/size_bytes");
}

TEST(Replies, UnknownFieldsAreIgnored) {
  Json body = encodeReply(exampleReplies()[3]);
  body["queue_position"] = 4;
  body["job"]["priority"] = 10;
  Result<Reply> back = decodeReply(body);
  ASSERT_TRUE(back.ok()) << back.error().describe();
}

TEST(Replies, ErrorsInRepliesHavePaths) {
  Json body = encodeReply(exampleReplies()[3]);
  body["job"]["state"] = "DONE";
  expectError(decodeReply(body), ErrorCode::kOutOfRange, "/job/state");
  body = encodeReply(exampleReplies()[4]);
  body["jobs"][1]["progress"]["fraction"] = 1.5;
  expectError(decodeReply(body), ErrorCode::kOutOfRange, "/jobs/1/progress/fraction");
  body = encodeReply(exampleReplies()[3]);
  body["job"]["created_at"] = "2026-12-13 16:43:55";
  expectError(decodeReply(body), ErrorCode::kInvalidArgument, "/job/created_at");
  body = encodeReply(exampleReplies()[1]);
  body["type"] = "launch";
  expectError(decodeReply(body), ErrorCode::kUnknownRequest, "/type");
}

TEST(Replies, UnknownErrorCodeReadsAsInternal) {
  Json body = encodeReply(exampleReplies()[11]);
  body["error"]["code"] = "some_future_code";
  Result<Reply> back = decodeReply(body);
  ASSERT_TRUE(back.ok()) << back.error().describe();
  const Error& e = std::get<Error>(back->body);
  EXPECT_EQ(e.code, ErrorCode::kInternal);
  EXPECT_NE(e.message.find("some_future_code"), std::string::npos);
}

TEST(ErrorCodes, NamesAreStableUniqueAndComplete) {
  // The service codes and their wire names: changing one breaks every client.
  const std::vector<std::pair<ErrorCode, std::string>> service = {
      {ErrorCode::kBadEnvelope, "bad_envelope"},
      {ErrorCode::kUnknownRequest, "unknown_request"},
      {ErrorCode::kNotFound, "not_found"},
      {ErrorCode::kForbidden, "forbidden"},
      {ErrorCode::kConflict, "conflict"},
      {ErrorCode::kUnavailable, "unavailable"},
      {ErrorCode::kVersionMismatch, "version_mismatch"},
      {ErrorCode::kQuotaExceeded, "quota_exceeded"},
  };
  for (const auto& [code, name] : service) EXPECT_EQ(errorCodeName(code), name);
  EXPECT_EQ(static_cast<int>(ErrorCode::kInternal), 11);  // the numbering before them is unchanged
  std::set<std::string> names;
  const int count = static_cast<int>(ErrorCode::kQuotaExceeded) + 1;
  for (int i = 0; i < count; ++i) {
    const auto code = static_cast<ErrorCode>(i);
    const std::string name(errorCodeName(code));
    EXPECT_TRUE(names.insert(name).second) << "duplicate name " << name;
    EXPECT_EQ(errorCodeFromName(name), code) << name;
  }
  // A code added after kQuotaExceeded must be added to errorCodeFromName's list (and PROTOCOL.md).
  EXPECT_EQ(errorCodeName(static_cast<ErrorCode>(count)), "internal");
  EXPECT_FALSE(errorCodeFromName("no_such_code"));
  EXPECT_TRUE(isRetryable(ErrorCode::kUnavailable));
  EXPECT_FALSE(isRetryable(ErrorCode::kNotFound));
}

// ---------------------------------------------------------------------------------------------------
// Job states and time

TEST(JobStates, NamesAndTransitions) {
  EXPECT_EQ(jobStateName(JobState::kCancelled), "CANCELLED");
  EXPECT_EQ(jobStateFromName("RUNNING"), JobState::kRunning);
  EXPECT_FALSE(jobStateFromName("running"));
  EXPECT_FALSE(isTerminal(JobState::kPending));
  EXPECT_FALSE(isTerminal(JobState::kRunning));
  EXPECT_TRUE(isTerminal(JobState::kCompleted));
  EXPECT_TRUE(isTerminal(JobState::kFailed));
  EXPECT_TRUE(isTerminal(JobState::kCancelled));
  EXPECT_TRUE(isValidTransition(JobState::kPending, JobState::kRunning));
  EXPECT_TRUE(isValidTransition(JobState::kPending, JobState::kCancelled));
  EXPECT_TRUE(isValidTransition(JobState::kRunning, JobState::kCompleted));
  EXPECT_TRUE(isValidTransition(JobState::kRunning, JobState::kPending));  // requeued after a lost worker
  EXPECT_FALSE(isValidTransition(JobState::kPending, JobState::kCompleted));
  // One table for wire and store: a job fails in an attempt, never straight from PENDING.
  EXPECT_FALSE(isValidTransition(JobState::kPending, JobState::kFailed));
  EXPECT_FALSE(isValidTransition(JobState::kRunning, JobState::kRunning));
  for (JobState to : {JobState::kPending, JobState::kRunning, JobState::kCompleted, JobState::kFailed,
                      JobState::kCancelled}) {
    EXPECT_FALSE(isValidTransition(JobState::kCompleted, to));
    EXPECT_FALSE(isValidTransition(JobState::kCancelled, to));
  }
}

TEST(Timestamps, FormatAndParse) {
  EXPECT_EQ(formatTimestamp(0), "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(formatTimestamp(1797180235123), "2026-12-13T16:43:55.123Z");
  EXPECT_EQ(formatTimestamp(951782400000), "2000-02-29T00:00:00.000Z");
  EXPECT_EQ(formatTimestamp(-1), "1969-12-31T23:59:59.999Z");
  EXPECT_EQ(*parseTimestamp("2026-12-13T16:43:55.123Z"), 1797180235123);
  EXPECT_EQ(*parseTimestamp("2026-12-13T16:43:55Z"), 1797180235000);
  EXPECT_EQ(*parseTimestamp("2026-12-13T16:43:55.5Z"), 1797180235500);
  EXPECT_EQ(*parseTimestamp("2026-12-13T16:43:55.123456Z"), 1797180235123);
  EXPECT_EQ(*parseTimestamp("1969-12-31T23:59:59.999Z"), -1);
  for (const char* bad : {"2026-12-13 16:43:55Z", "2026-12-13T16:43:55", "2026-12-13T16:43:55+01:00",
                          "2026-02-30T00:00:00Z", "2026-12-13T24:00:00Z", "2026-12-13T16:43Z",
                          "2026-12-13T16:43:55.Z", "2026-12-13T16:43:55.1234567890Z", ""}) {
    EXPECT_FALSE(parseTimestamp(bad).ok()) << bad;
  }
}

// ---------------------------------------------------------------------------------------------------
// Sweeps

const Json kSweepBase =
    Json::parse(R"({"grain_model": "voronoi", "d_m": 0.002, "R_i_m": 0.01, "H_i_m": 0.02})");

TEST(Sweep, CountAndOrderAreTheCartesianProductLastAxisFastest) {
  // Given out of key order on purpose: the expansion order is the key order, not the text order.
  const SweepGrid grid = {{"mu_p", {0.2, 0.4}}, {"alpha", {1, 2, 3}}, {"R_i_over_d", {5, 10}}};
  Result<std::vector<SweepPoint>> points = expandSweep(kSweepBase, grid);
  ASSERT_TRUE(points.ok()) << points.error().describe();
  ASSERT_EQ(points->size(), 12u);
  // Key order: R_i_over_d < alpha < mu_p (byte order, capitals first).
  const std::vector<std::tuple<double, double, double>> expected = {
      {5, 1, 0.2},  {5, 1, 0.4},  {5, 2, 0.2},  {5, 2, 0.4},  {5, 3, 0.2},  {5, 3, 0.4},
      {10, 1, 0.2}, {10, 1, 0.4}, {10, 2, 0.2}, {10, 2, 0.4}, {10, 3, 0.2}, {10, 3, 0.4},
  };
  for (std::size_t i = 0; i < points->size(); ++i) {
    const SweepPoint& p = (*points)[i];
    const auto& [rel, alpha, mu] = expected[i];
    EXPECT_EQ(p.index, i);
    EXPECT_EQ(p.point, (Json{{"R_i_over_d", rel}, {"alpha", alpha}, {"mu_p", mu}})) << i;
    // The axes replaced the base's R_i_m and H_i_m (their alternatives).
    EXPECT_DOUBLE_EQ(p.config.R_i_m, rel * 0.002) << i;
    EXPECT_DOUBLE_EQ(p.config.H_i_m, alpha * rel * 0.002) << i;
    EXPECT_EQ(p.config.mu_p, mu) << i;
    EXPECT_EQ(p.config.d_m, 0.002);
  }
}

TEST(Sweep, ExpansionIsDeterministic) {
  const SweepGrid grid = {{"seed", {1, 2, 3}}, {"restitution", {0.1, 0.5}}};
  Result<std::vector<SweepPoint>> a = expandSweep(kSweepBase, grid);
  Result<std::vector<SweepPoint>> b = expandSweep(kSweepBase, grid);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->size(), 6u);
  for (std::size_t i = 0; i < a->size(); ++i) {
    EXPECT_EQ(encodeColumnConfig((*a)[i].config), encodeColumnConfig((*b)[i].config));
  }
  // restitution < seed in key order: seed varies fastest.
  EXPECT_EQ((*a)[1].config.seed, 2u);
  EXPECT_EQ((*a)[1].config.restitution, 0.1);
  EXPECT_EQ((*a)[3].config.seed, 1u);
  EXPECT_EQ((*a)[3].config.restitution, 0.5);
}

TEST(Sweep, ReplicateSeedsStartAtTheBaseSeedAndTheJobsNameTheirPoint) {
  Result<std::vector<Json>> s = replicateSeeds(kSweepBase, 3);  // no seed in the base: the default, 1
  ASSERT_TRUE(s.ok()) << s.error().describe();
  EXPECT_EQ(*s, (std::vector<Json>{1, 2, 3}));
  Json base = kSweepBase;
  base["seed"] = 40;
  s = replicateSeeds(base, 2);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(*s, (std::vector<Json>{40, 41}));
  // With the seed axis, a point's replicates differ only in their seed.
  Result<std::vector<SweepPoint>> points = expandSweep(base, {{"mu_p", {0.2, 0.4}}, {"seed", *s}});
  ASSERT_TRUE(points.ok());
  ASSERT_EQ(points->size(), 4u);
  EXPECT_EQ((*points)[1].config.seed, 41u);
  EXPECT_EQ(replicateOf((*points)[0].point), replicateOf((*points)[1].point));
  EXPECT_NE(replicateOf((*points)[1].point), replicateOf((*points)[2].point));
  EXPECT_EQ(replicateOf((*points)[2].point), R"({"mu_p":0.4})");
  expectError(replicateSeeds(base, 0), ErrorCode::kOutOfRange, "/seeds");
  base["seed"] = -1;
  expectError(replicateSeeds(base, 2), ErrorCode::kWrongType, "/base/seed");
  base["seed"] = std::numeric_limits<std::uint64_t>::max() - 1;
  EXPECT_TRUE(replicateSeeds(base, 2).ok());
  expectError(replicateSeeds(base, 3), ErrorCode::kOutOfRange, "/seeds");
}

TEST(Sweep, FailingGridPointIsNamed) {
  const SweepGrid grid = {{"R_i_over_d", {5, 10}}, {"mu_p", {0.4, 3.0}}};
  Result<std::vector<SweepPoint>> r = expandSweep(kSweepBase, grid);
  expectError(r, ErrorCode::kOutOfRange, "/grid/mu_p/1");
  // The first failing point in expansion order: R_i_over_d = 5, mu_p = 3 is point 1.
  EXPECT_EQ(r.error().message.rfind("grid point 1 {\"R_i_over_d\":5,\"mu_p\":3.0}: ", 0), 0u)
      << r.error().message;
}

TEST(Sweep, BaseErrorsAndCombinationErrorsAreUnderBase) {
  Json base = kSweepBase;
  base["mu_w"] = 5;
  expectError(expandSweep(base, {{"mu_p", {0.2}}}), ErrorCode::kOutOfRange, "/base/mu_w");
  // R_i / d = 400 at alpha 2 is far more grains than max_grains allows: the limit lives in the base.
  Result<std::vector<SweepPoint>> r = expandSweep(kSweepBase, {{"R_i_over_d", {5, 400}}});
  expectError(r, ErrorCode::kLimitExceeded, "/base/max_grains");
  EXPECT_EQ(r.error().message.rfind("grid point 1 ", 0), 0u) << r.error().message;
  Json incomplete = kSweepBase;
  incomplete.erase("grain_model");
  expectError(expandSweep(incomplete, {{"mu_p", {0.2}}}), ErrorCode::kMissingField, "/base/grain_model");
  expectError(expandSweep(Json::array(), {{"mu_p", {0.2}}}), ErrorCode::kWrongType, "/base");
}

TEST(Sweep, GridShapeErrors) {
  expectError(expandSweep(kSweepBase, {}), ErrorCode::kInvalidArgument, "/grid");
  expectError(expandSweep(kSweepBase, {{"mu_p", {}}}), ErrorCode::kInvalidArgument, "/grid/mu_p");
  expectError(expandSweep(kSweepBase, {{"mu_p", {0.2, 0.3, 0.2}}}), ErrorCode::kInvalidArgument,
              "/grid/mu_p/2");
  expectError(expandSweep(kSweepBase, {{"mu_pp", {0.2}}}), ErrorCode::kUnknownField, "/grid/mu_pp");
  expectError(expandSweep(kSweepBase, {{"schema", {"runout.column/1"}}}), ErrorCode::kInvalidArgument,
              "/grid/schema");
  expectError(expandSweep(kSweepBase, {{"R_i_m", {0.01}}, {"R_i_over_d", {5}}}), ErrorCode::kInvalidArgument,
              "/grid/R_i_over_d");
  expectError(expandSweep(kSweepBase, {{"grain_model", {"voronoi", "cube"}}}), ErrorCode::kOutOfRange,
              "/grid/grain_model/1");
}

TEST(Sweep, PointLimit) {
  const SweepGrid grid = {{"mu_p", {0.1, 0.2, 0.3}}, {"seed", {1, 2, 3, 4}}};
  EXPECT_TRUE(expandSweep(kSweepBase, grid, 12).ok());
  expectError(expandSweep(kSweepBase, grid, 11), ErrorCode::kLimitExceeded, "/grid");
  Result<std::vector<SweepPoint>> small = expandSweep(kSweepBase, grid, 11);
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.error().message.find("has 12 points (3 x 4)"), std::string::npos) << small.error().message;
  // A product past the size_t range: 65536^5 = 2^80 points, not a wrapped-around small count.
  std::vector<Json> many;
  for (int i = 0; i < 65536; ++i) many.emplace_back(i);
  SweepGrid huge;
  for (const char* key : {"seed", "max_grains", "mu_p", "mu_w", "mu_tube"}) huge[key] = many;
  Result<std::vector<SweepPoint>> r = expandSweep(kSweepBase, huge);
  expectError(r, ErrorCode::kLimitExceeded, "/grid");
  EXPECT_NE(r.error().message.find("more than 1000"), std::string::npos) << r.error().message;
}

TEST(Sweep, SweepRequestValidatesEveryPoint) {
  expectError(decodeText("sweep", R"({"idempotency_key": "k",
      "base": {"grain_model": "voronoi", "d_m": 0.002, "alpha": 2},
      "grid": {"R_i_over_d": [5, 2000]}})"),
              ErrorCode::kOutOfRange, "/grid/R_i_over_d/1");
}

// ---------------------------------------------------------------------------------------------------
// The protocol document and the schemas agree with the code

/// The ```json blocks of PROTOCOL.md.
std::vector<Json> protocolExamples() {
  const std::string doc = readFile(std::string(RUNOUT_SOURCE_DIR) + "/proto/PROTOCOL.md");
  EXPECT_FALSE(doc.empty()) << "proto/PROTOCOL.md not found";
  std::vector<Json> out;
  std::size_t pos = 0;
  while ((pos = doc.find("```json\n", pos)) != std::string::npos) {
    pos += 8;
    const std::size_t end = doc.find("```", pos);
    if (end == std::string::npos) break;
    Json j = Json::parse(doc.substr(pos, end - pos), nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << "not JSON:\n" << doc.substr(pos, end - pos);
    out.push_back(std::move(j));
    pos = end + 3;
  }
  return out;
}

TEST(ProtocolDoc, EveryExampleDecodes) {
  std::size_t requests = 0;
  std::size_t replies = 0;
  std::set<std::string> request_types;
  std::set<std::string> reply_types;
  for (const Json& example : protocolExamples()) {
    ASSERT_TRUE(example.is_object());
    if (example.contains("ok")) {
      // A fetch reply's chunk is described by size_bytes; give it a frame of that size.
      std::vector<std::string> binary;
      if (example.value("type", "") == "fetch")
        binary.emplace_back(example.at("size_bytes").get<std::size_t>(), 'x');
      Result<Reply> r = decodeReply(example, binary);
      EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().describe()) << "\n" << example.dump(2);
      if (r.ok()) reply_types.insert(std::string(replyTypeName(*r)));
      ++replies;
    } else {
      Result<Request> r = decodeRequest(example);
      EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().describe()) << "\n" << example.dump(2);
      if (r.ok()) request_types.insert(std::string(requestTypeName(r->type())));
      ++requests;
    }
  }
  // Every request type has an example request and an example reply, plus an event and an error.
  EXPECT_EQ(request_types.size(), std::variant_size_v<RequestBody>) << requests << " request examples";
  EXPECT_EQ(reply_types.size(), std::variant_size_v<ReplyBody>) << replies << " reply examples";
}

TEST(ProtocolDoc, EveryErrorCodeIsInTheTable) {
  const std::string doc = readFile(std::string(RUNOUT_SOURCE_DIR) + "/proto/PROTOCOL.md");
  for (int i = 1; i <= static_cast<int>(ErrorCode::kVersionMismatch); ++i) {
    const std::string cell = "| `" + std::string(errorCodeName(static_cast<ErrorCode>(i))) + "` |";
    EXPECT_NE(doc.find(cell), std::string::npos) << cell;
  }
}

Json loadSchema(const std::string& name) {
  const std::string text = readFile(std::string(RUNOUT_SOURCE_DIR) + "/proto/schemas/" + name);
  Json j = Json::parse(text, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << name << " is not JSON";
  EXPECT_EQ(j.value("$schema", ""), "https://json-schema.org/draft/2020-12/schema") << name;
  return j;
}

TEST(Schemas, RequestSchemasListExactlyTheFieldsOfEachRequest) {
  const Json schema = loadSchema("request.schema.json");
  for (const Request& request : exampleRequests()) {
    const std::string type(requestTypeName(request.type()));
    ASSERT_TRUE(schema["$defs"].contains(type)) << type;
    const Json& def = schema["$defs"][type];
    EXPECT_EQ(def.value("additionalProperties", true), false) << type;
    // The example requests set every optional field, so their keys are all the keys there are; cancel's
    // two targets exclude each other, so its keys are those of both forms.
    std::set<std::string> keys = keysOf(encodeRequest(request));
    if (request.type() == RequestType::kCancel) {
      keys.merge(keysOf(encodeRequest(Request{"r", "u", CancelRequest{std::nullopt, "s-1"}})));
    }
    EXPECT_EQ(keysOf(def["properties"]), keys) << type;
    for (const Json& required : def["required"]) {
      Json body = encodeRequest(request);
      body.erase(required.get<std::string>());
      Result<Request> r = decodeRequest(body);
      ASSERT_FALSE(r.ok()) << type << " decodes without " << required;
      EXPECT_EQ(r.error().code, ErrorCode::kMissingField) << type << ": " << r.error().describe();
    }
  }
}

TEST(Schemas, ReplySchemasListExactlyTheFieldsOfEachReply) {
  const Json schema = loadSchema("reply.schema.json");
  for (const Reply& reply : exampleReplies()) {
    const std::string type(replyTypeName(reply));
    ASSERT_TRUE(schema["$defs"].contains(type)) << type;
    EXPECT_EQ(keysOf(schema["$defs"][type]["properties"]), keysOf(encodeReply(reply))) << type;
  }
  const Json common = loadSchema("common.schema.json");
  EXPECT_EQ(keysOf(common["$defs"]["job_status"]["properties"]), keysOf(encodeJobStatus(exampleJob())));
}

TEST(Schemas, ColumnConfigSchemaHasEveryKeyTheDecoderKnows) {
  const Json schema = loadSchema("column_config.schema.json");
  const Json& props = schema["properties"];
  // Every key of the canonical form, plus the two alternatives.
  std::set<std::string> expected = keysOf(Json::parse(encodeColumnConfig(ColumnConfig{})));
  expected.insert("R_i_over_d");
  expected.insert("alpha");
  expected.insert("contact_model");  // in the canonical form only when "patch"
  expected.insert("threads");        // in the canonical form only when not 1
  // Written only where they apply: sphere_build for spheres, conventions when not "runout".
  expected.insert("sphere_build");
  expected.insert("conventions");
  expected.insert("floor");  // in the canonical form only when "rough"
  EXPECT_EQ(keysOf(props), expected);
  // The schema's bounds are the decoder's: an inclusive bound decodes, an exclusive one and a value just
  // past an inclusive one do not. The radius and height pairs, d_m and max_grains also have derived bounds
  // (R_i / d, alpha, the grain count) that a lone value would trip; test_column_config.cpp covers those.
  const std::set<std::string> derived = {"R_i_m", "R_i_over_d", "H_i_m", "alpha", "d_m", "max_grains"};
  int checked = 0;
  for (const auto& [key, prop] : props.items()) {
    if (derived.count(key)) continue;
    auto decodes = [&](const Json& value) {
      Json doc = kSweepBase;
      doc[key] = value;
      return decodeColumnConfig(doc.dump()).ok();
    };
    if (prop.contains("minimum")) {
      const double lo = prop["minimum"].get<double>();
      EXPECT_TRUE(decodes(prop["minimum"])) << key;
      EXPECT_FALSE(decodes(lo - 1e-9)) << key;
      ++checked;
    }
    if (prop.contains("enum")) {  // every listed value decodes, an unlisted one does not
      for (const Json& v : prop["enum"]) EXPECT_TRUE(decodes(v)) << key << " = " << v.dump();
      EXPECT_FALSE(decodes("not-a-listed-value")) << key;
    }
    if (prop.contains("exclusiveMinimum")) {
      EXPECT_FALSE(decodes(prop["exclusiveMinimum"])) << key;
      ++checked;
    }
    if (prop.contains("maximum")) {
      const double hi = prop["maximum"].get<double>();
      EXPECT_TRUE(decodes(prop["maximum"])) << key;
      EXPECT_FALSE(decodes(hi + 1e-9 * (1 + hi))) << key;
      ++checked;
    }
  }
  EXPECT_GE(checked, 2 * 19);  // every real field has two bounds
}

}  // namespace
}  // namespace runout::proto
