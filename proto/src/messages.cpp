// Names and the request codecs. The job record and replies are in replies.cpp, sweeps in sweep.cpp.
#include "proto/messages.h"

#include <array>
#include <limits>
#include <utility>

#include "json_fields.h"

namespace runout::proto {
namespace {

using detail::Fields;
using detail::makeError;
using detail::Presence;
using detail::TextRule;

constexpr std::array<std::string_view, 10> kRequestTypeNames = {
    "hello", "submit", "sweep", "status", "list", "watch", "cancel", "result", "fetch", "ping"};
static_assert(kRequestTypeNames.size() == std::variant_size_v<RequestBody>);

// Fields each request type knows besides the common ones (type, request_id, user), by RequestType.
constexpr std::string_view kCommonKeys[] = {"type", "request_id", "user"};
const std::array<std::vector<std::string_view>, 10> kRequestKeys = {{
    {"protocol_version", "client_version"},
    {"config", "idempotency_key"},
    {"base", "grid", "idempotency_key"},
    {"job_id"},
    {"states", "sweep_id", "owner", "limit", "cursor"},
    {"job_id"},
    {"job_id", "sweep_id"},
    {"job_id"},
    {"job_id", "file", "offset", "max_bytes"},
    {},
}};

// ---------------------------------------------------------------------------------------------------
// Request bodies

Json encodeBody(const HelloRequest& r) {
  return Json{{"protocol_version", r.protocol_version}, {"client_version", r.client_version}};
}
Json encodeBody(const SubmitRequest& r) {
  return Json{{"config", Json::parse(encodeColumnConfig(r.config))}, {"idempotency_key", r.idempotency_key}};
}
Json encodeBody(const SweepRequest& r) {
  Json grid = Json::object();
  for (const auto& [key, values] : r.grid) grid[key] = values;
  return Json{{"base", r.base}, {"grid", std::move(grid)}, {"idempotency_key", r.idempotency_key}};
}
Json encodeBody(const StatusRequest& r) { return Json{{"job_id", r.job_id}}; }
Json encodeBody(const ListRequest& r) {
  Json states = Json::array();
  for (JobState s : r.states) states.push_back(jobStateName(s));
  Json j{{"states", std::move(states)}, {"limit", r.limit}};
  if (r.sweep_id) j["sweep_id"] = *r.sweep_id;
  if (r.owner) j["owner"] = *r.owner;
  if (r.cursor) j["cursor"] = *r.cursor;
  return j;
}
Json encodeBody(const WatchRequest& r) { return Json{{"job_id", r.job_id}}; }
Json encodeBody(const CancelRequest& r) {
  Json j = Json::object();
  if (r.job_id) j["job_id"] = *r.job_id;
  if (r.sweep_id) j["sweep_id"] = *r.sweep_id;
  return j;
}
Json encodeBody(const ResultRequest& r) { return Json{{"job_id", r.job_id}}; }
Json encodeBody(const FetchRequest& r) {
  return Json{{"job_id", r.job_id}, {"file", r.file}, {"offset", r.offset}, {"max_bytes", r.max_bytes}};
}
Json encodeBody(const PingRequest&) { return Json::object(); }

RequestBody decodeHello(Fields& f) {
  HelloRequest r;
  r.protocol_version = f.signedInt("protocol_version", Presence::kRequired, 0, 1, 99);
  r.client_version = f.optText("client_version", TextRule::kAny).value_or("");
  return r;
}

RequestBody decodeSubmit(Fields& f) {
  SubmitRequest r;
  const Json* config = f.object("config", Presence::kRequired);
  r.idempotency_key = f.text("idempotency_key", TextRule::kToken);
  if (!f.ok()) return r;
  Result<ColumnConfig> c = decodeColumnConfig(detail::dumpSafe(*config));
  if (!c) {
    Error e = c.error();
    e.path = f.pathOf("config") + e.path;
    f.fail(std::move(e));
    return r;
  }
  r.config = *c;
  return r;
}

RequestBody decodeSweep(Fields& f) {
  SweepRequest r;
  const Json* base = f.object("base", Presence::kRequired);
  const Json* grid = f.object("grid", Presence::kRequired);
  if (grid) {
    for (const auto& [key, values] : grid->items()) {
      if (!values.is_array()) {
        f.fail(makeError(ErrorCode::kWrongType, detail::childPath(f.pathOf("grid"), key),
                         "expected an array of values, got " + detail::describeValue(values)));
        break;
      }
      r.grid[key] = values.get<std::vector<Json>>();
    }
  }
  r.idempotency_key = f.text("idempotency_key", TextRule::kToken);
  if (!f.ok()) return r;
  r.base = *base;
  // Every point is validated here, so a sweep that decodes expands without error (at this limit).
  Result<std::vector<SweepPoint>> points = expandSweep(r.base, r.grid);
  if (!points) {
    Error e = points.error();
    e.path = f.path() + e.path;
    f.fail(std::move(e));
  }
  return r;
}

RequestBody decodeList(Fields& f) {
  ListRequest r;
  if (const Json* states = f.array("states", Presence::kOptional)) {
    for (std::size_t i = 0; i < states->size(); ++i) {
      const Json& s = (*states)[i];
      const std::string path = detail::childPath(f.pathOf("states"), i);
      if (!s.is_string()) {
        f.fail(makeError(ErrorCode::kWrongType, path, "expected a string, got " + detail::describeValue(s)));
        break;
      }
      const std::string name = s.get<std::string>();
      const std::optional<JobState> known = jobStateFromName(name);
      if (known) r.states.push_back(*known);
      if (!known) {
        f.fail(makeError(ErrorCode::kOutOfRange, path,
                         detail::quoteBytes(name) +
                             " is not a job state; allowed PENDING, RUNNING, COMPLETED, FAILED, CANCELLED"));
        break;
      }
    }
  }
  r.sweep_id = f.optText("sweep_id", TextRule::kName);
  r.owner = f.optText("owner", TextRule::kName);
  r.limit = f.signedInt("limit", Presence::kOptional, kDefaultListLimit, 1, kMaxListLimit);
  r.cursor = f.optText("cursor", TextRule::kToken);
  return r;
}

RequestBody decodeCancel(Fields& f) {
  CancelRequest r;
  r.job_id = f.optText("job_id", TextRule::kName);
  r.sweep_id = f.optText("sweep_id", TextRule::kName);
  if (!f.ok()) return r;
  if (r.job_id && r.sweep_id) {
    f.fail(makeError(ErrorCode::kInvalidArgument, f.pathOf("sweep_id"),
                     "give exactly one of /job_id and /sweep_id, not both"));
  } else if (!r.job_id && !r.sweep_id) {
    f.fail(makeError(ErrorCode::kMissingField, f.pathOf("job_id"),
                     "missing field; give exactly one of /job_id or /sweep_id"));
  }
  return r;
}

RequestBody decodeFetch(Fields& f) {
  FetchRequest r;
  r.job_id = f.text("job_id", TextRule::kName);
  r.file = f.text("file", TextRule::kFileName);
  r.offset = f.unsignedInt("offset", Presence::kOptional, 0, 0, std::numeric_limits<std::uint64_t>::max());
  r.max_bytes = f.unsignedInt("max_bytes", Presence::kOptional, kDefaultChunkBytes, 1, kMaxChunkBytes);
  return r;
}

RequestBody decodeBody(RequestType type, Fields& f) {
  switch (type) {
    case RequestType::kHello:
      return decodeHello(f);
    case RequestType::kSubmit:
      return decodeSubmit(f);
    case RequestType::kSweep:
      return decodeSweep(f);
    case RequestType::kStatus:
      return StatusRequest{f.text("job_id", TextRule::kName)};
    case RequestType::kList:
      return decodeList(f);
    case RequestType::kWatch:
      return WatchRequest{f.text("job_id", TextRule::kName)};
    case RequestType::kCancel:
      return decodeCancel(f);
    case RequestType::kResult:
      return ResultRequest{f.text("job_id", TextRule::kName)};
    case RequestType::kFetch:
      return decodeFetch(f);
    case RequestType::kPing:
      return PingRequest{};
  }
  return PingRequest{};
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Names

std::string_view requestTypeName(RequestType type) {
  return kRequestTypeNames.at(static_cast<std::size_t>(type));
}

std::optional<RequestType> requestTypeFromName(std::string_view name) {
  for (std::size_t i = 0; i < kRequestTypeNames.size(); ++i) {
    if (kRequestTypeNames[i] == name) return static_cast<RequestType>(i);
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------------
// Requests

Json encodeRequest(const Request& request) {
  Json j = std::visit([](const auto& body) { return encodeBody(body); }, request.body);
  j["type"] = requestTypeName(request.type());
  j["request_id"] = request.request_id;
  j["user"] = request.user;
  return j;
}

Result<Request> decodeRequest(const Json& body) {
  if (std::optional<Error> e = detail::requireObject(body, "")) {
    e->message += " as the request";
    return *e;
  }
  Fields f(body, "");
  const std::string type_name = f.text("type", TextRule::kAny);
  if (!f.ok()) return f.error();
  const std::optional<RequestType> type = requestTypeFromName(type_name);
  if (!type) {
    std::string known;
    for (std::string_view n : kRequestTypeNames) known += (known.empty() ? "" : ", ") + std::string(n);
    return makeError(ErrorCode::kUnknownRequest, "/type",
                     "unknown request type " + detail::quoteBytes(type_name) + "; known: " + known);
  }
  std::vector<std::string_view> known(std::begin(kCommonKeys), std::end(kCommonKeys));
  const std::vector<std::string_view>& own = kRequestKeys.at(static_cast<std::size_t>(*type));
  known.insert(known.end(), own.begin(), own.end());
  f.rejectUnknown(known.data(), known.size());

  Request request;
  request.request_id = f.text("request_id", TextRule::kToken);
  request.user = f.text("user", TextRule::kName);
  if (!f.ok()) return f.error();
  request.body = decodeBody(*type, f);
  if (!f.ok()) return f.error();
  return request;
}

Result<Request> decodeRequestFrames(const Frames& frames, std::size_t max_message_bytes) {
  Result<Envelope> env = decodeEnvelope(frames, max_message_bytes);
  if (!env) return env.error();
  if (!env->binary.empty()) {
    return makeError(ErrorCode::kBadEnvelope, "",
                     "a request carries no binary frames; got " + std::to_string(env->binary.size()));
  }
  return decodeRequest(env->body);
}

Frames encodeRequestFrames(const Request& request) { return encodeEnvelope(encodeRequest(request)); }

std::string peekRequestId(const Json& body) {
  if (!body.is_object()) return {};
  auto it = body.find("request_id");
  if (it == body.end() || !it->is_string()) return {};
  std::string id = it->get<std::string>();
  // Echo only an id that is itself valid, so an error reply never carries arbitrary bytes back.
  return detail::checkText(id, TextRule::kToken).empty() ? id : std::string();
}

}  // namespace runout::proto
