// The job record, progress events and the reply codecs. Reply decoding is lenient about fields it does
// not know (a newer server may add some) and strict about the types and ranges of those it does.
#include <array>
#include <limits>
#include <utility>

#include "json_fields.h"
#include "proto/messages.h"

namespace runout::proto {
namespace {

using detail::Fields;
using detail::makeError;
using detail::Presence;
using detail::TextRule;

constexpr double kUnbounded = std::numeric_limits<double>::max();
constexpr std::uint64_t kAnyU64 = std::numeric_limits<std::uint64_t>::max();
constexpr std::int64_t kAnyI64 = std::numeric_limits<std::int64_t>::max();

// Every code, in enum order; tests check that this list is complete.
constexpr std::array<ErrorCode, 20> kAllErrorCodes = {
    ErrorCode::kOk,
    ErrorCode::kParseError,
    ErrorCode::kWrongType,
    ErrorCode::kMissingField,
    ErrorCode::kUnknownField,
    ErrorCode::kOutOfRange,
    ErrorCode::kInvalidArgument,
    ErrorCode::kLimitExceeded,
    ErrorCode::kNumerical,
    ErrorCode::kCancelled,
    ErrorCode::kIo,
    ErrorCode::kInternal,
    ErrorCode::kBadEnvelope,
    ErrorCode::kUnknownRequest,
    ErrorCode::kNotFound,
    ErrorCode::kForbidden,
    ErrorCode::kConflict,
    ErrorCode::kUnavailable,
    ErrorCode::kVersionMismatch,
    ErrorCode::kQuotaExceeded,
};

constexpr std::string_view kEventType = "event";
constexpr std::string_view kErrorType = "error";
constexpr std::array<std::string_view, 2> kEventKindNames = {"state", "progress"};
constexpr std::string_view kStateList = "PENDING, RUNNING, COMPLETED, FAILED, CANCELLED";

Json optionalText(const std::optional<std::string>& s) { return s ? Json(*s) : Json(nullptr); }
Json optionalTime(const std::optional<UnixMillis>& t) {
  return t ? Json(formatTimestamp(*t)) : Json(nullptr);
}

JobState readState(Fields& f, std::string_view key) {
  const std::string name = f.text(key, TextRule::kAny);
  if (!f.ok()) return JobState::kPending;
  std::optional<JobState> state = jobStateFromName(name);
  if (!state) {
    f.fail(makeError(ErrorCode::kOutOfRange, f.pathOf(key),
                     detail::quoteBytes(name) + " is not a job state; allowed " + std::string(kStateList)));
    return JobState::kPending;
  }
  return *state;
}

Json encodeProgress(const Progress& p) {
  Json j{{"fraction", p.fraction},
         {"time_s", p.time_s},
         {"kinetic_energy_J", p.kinetic_energy_J},
         {"eta_s", p.eta_s ? Json(*p.eta_s) : Json(nullptr)}};
  if (p.phase) {
    // Additive fields (PROTOCOL.md 5.11): only with a phase, so records without one look as before.
    auto opt = [](const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); };
    j["phase"] = *p.phase;
    j["phase_fraction"] = opt(p.phase_fraction);
    j["phase_eta_s"] = opt(p.phase_eta_s);
    j["phase_time_s"] = opt(p.phase_time_s);
    j["phase_estimate"] = p.phase_estimate ? Json(*p.phase_estimate) : Json(nullptr);
  }
  return j;
}

Progress decodeProgress(Fields& parent, std::string_view key) {
  Progress p;
  const Json* obj = parent.object(key, Presence::kRequired);
  if (!obj) return p;
  Fields f(*obj, parent.pathOf(key));
  p.fraction = f.real("fraction", Presence::kRequired, 0.0, 0.0, 1.0);
  p.time_s = f.real("time_s", Presence::kRequired, 0.0, 0.0, kUnbounded);
  p.kinetic_energy_J = f.real("kinetic_energy_J", Presence::kRequired, 0.0, 0.0, kUnbounded);
  p.eta_s = f.optReal("eta_s", 0.0, kUnbounded);
  p.phase = f.optText("phase", TextRule::kName);
  p.phase_fraction = f.optReal("phase_fraction", 0.0, 1.0);
  p.phase_eta_s = f.optReal("phase_eta_s", 0.0, kUnbounded);
  p.phase_time_s = f.optReal("phase_time_s", 0.0, kUnbounded);
  p.phase_estimate = f.optText("phase_estimate", TextRule::kName);
  if (!f.ok()) parent.fail(f.error());
  return p;
}

/// A member that is a JobStatus.
JobStatus readJob(Fields& f, std::string_view key) {
  const Json* v = f.object(key, Presence::kRequired);
  if (!v) return {};
  Result<JobStatus> job = decodeJobStatus(*v, f.pathOf(key));
  if (!job) {
    f.fail(job.error());
    return {};
  }
  return *job;
}

/// A member that is an array of JobStatus.
std::vector<JobStatus> readJobs(Fields& f, std::string_view key) {
  std::vector<JobStatus> jobs;
  const Json* v = f.array(key, Presence::kRequired);
  if (!v) return jobs;
  for (std::size_t i = 0; i < v->size(); ++i) {
    Result<JobStatus> job = decodeJobStatus((*v)[i], detail::childPath(f.pathOf(key), i));
    if (!job) {
      f.fail(job.error());
      return {};
    }
    jobs.push_back(std::move(*job));
  }
  return jobs;
}

Json encodeJobs(const std::vector<JobStatus>& jobs) {
  Json a = Json::array();
  for (const JobStatus& j : jobs) a.push_back(encodeJobStatus(j));
  return a;
}

// ---------------------------------------------------------------------------------------------------
// Reply bodies

Json encodeBody(const HelloReply& r) {
  return Json{{"protocol_version", r.protocol_version},
              {"server_version", r.server_version},
              {"user", r.user},
              {"limits",
               {{"max_message_bytes", r.limits.max_message_bytes},
                {"max_chunk_bytes", r.limits.max_chunk_bytes},
                {"max_sweep_points", r.limits.max_sweep_points},
                {"max_list_limit", r.limits.max_list_limit}}}};
}
Json encodeBody(const SubmitReply& r) {
  return Json{{"job", encodeJobStatus(r.job)}, {"duplicate", r.duplicate}};
}
Json encodeBody(const SweepReply& r) {
  Json jobs = Json::array();
  for (const SweepJob& j : r.jobs) jobs.push_back(Json{{"job_id", j.job_id}, {"point", j.point}});
  return Json{{"sweep_id", r.sweep_id}, {"jobs", std::move(jobs)}, {"duplicate", r.duplicate}};
}
Json encodeBody(const StatusReply& r) { return Json{{"job", encodeJobStatus(r.job)}}; }
Json encodeBody(const ListReply& r) {
  return Json{{"jobs", encodeJobs(r.jobs)}, {"next_cursor", optionalText(r.next_cursor)}};
}
Json encodeBody(const WatchReply& r) { return Json{{"job", encodeJobStatus(r.job)}}; }
Json encodeBody(const CancelReply& r) { return Json{{"jobs", encodeJobs(r.jobs)}}; }
Json encodeBody(const ResultReply& r) {
  Json files = Json::array();
  for (const FileInfo& f : r.files) files.push_back(Json{{"name", f.name}, {"size_bytes", f.size_bytes}});
  return Json{{"job_id", r.job_id}, {"summary", r.summary}, {"files", std::move(files)}};
}
Json encodeBody(const FetchReply& r) {
  return Json{{"job_id", r.job_id},           {"file", r.file},
              {"offset", r.offset},           {"size_bytes", r.chunk.size()},
              {"total_bytes", r.total_bytes}, {"eof", r.eof}};
}
Json encodeBody(const PingReply& r) { return Json{{"server_time", formatTimestamp(r.server_time_ms)}}; }
Json encodeBody(const ProgressEvent& e) {
  return Json{{"job_id", e.job_id},
              {"seq", e.seq},
              {"at", formatTimestamp(e.at_ms)},
              {"kind", kEventKindNames.at(static_cast<std::size_t>(e.kind))},
              {"state", jobStateName(e.state)},
              {"progress", encodeProgress(e.progress)},
              {"error", optionalText(e.error)}};
}
Json encodeBody(const Error& e) {
  return Json{{"error", {{"code", errorCodeName(e.code)}, {"message", e.message}, {"path", e.path}}}};
}

HelloReply decodeHello(Fields& f) {
  HelloReply r;
  r.protocol_version = f.signedInt("protocol_version", Presence::kRequired, 0, 1, 99);
  r.server_version = f.text("server_version", TextRule::kAny);
  r.user = f.text("user", TextRule::kName);
  const Json* limits = f.object("limits", Presence::kRequired);
  if (!limits) return r;
  Fields l(*limits, f.pathOf("limits"));
  r.limits.max_message_bytes = l.unsignedInt("max_message_bytes", Presence::kRequired, 0, 1, kAnyU64);
  r.limits.max_chunk_bytes = l.unsignedInt("max_chunk_bytes", Presence::kRequired, 0, 1, kAnyU64);
  r.limits.max_sweep_points = l.unsignedInt("max_sweep_points", Presence::kRequired, 0, 1, kAnyU64);
  r.limits.max_list_limit = l.signedInt("max_list_limit", Presence::kRequired, 0, 1, kAnyI64);
  if (!l.ok()) f.fail(l.error());
  return r;
}

SweepReply decodeSweep(Fields& f) {
  SweepReply r;
  r.sweep_id = f.text("sweep_id", TextRule::kName);
  if (const Json* jobs = f.array("jobs", Presence::kRequired)) {
    for (std::size_t i = 0; i < jobs->size() && f.ok(); ++i) {
      const std::string path = detail::childPath(f.pathOf("jobs"), i);
      if (std::optional<Error> e = detail::requireObject((*jobs)[i], path)) {
        f.fail(*e);
        break;
      }
      Fields j((*jobs)[i], path);
      SweepJob job;
      job.job_id = j.text("job_id", TextRule::kName);
      if (const Json* point = j.object("point", Presence::kRequired)) job.point = *point;
      if (!j.ok()) f.fail(j.error());
      r.jobs.push_back(std::move(job));
    }
  }
  r.duplicate = f.boolean("duplicate", Presence::kRequired);
  return r;
}

ResultReply decodeResult(Fields& f) {
  ResultReply r;
  r.job_id = f.text("job_id", TextRule::kName);
  if (const Json* summary = f.object("summary", Presence::kRequired)) r.summary = *summary;
  if (const Json* files = f.array("files", Presence::kRequired)) {
    for (std::size_t i = 0; i < files->size() && f.ok(); ++i) {
      const std::string path = detail::childPath(f.pathOf("files"), i);
      if (std::optional<Error> e = detail::requireObject((*files)[i], path)) {
        f.fail(*e);
        break;
      }
      Fields file((*files)[i], path);
      FileInfo info;
      info.name = file.text("name", TextRule::kFileName);
      info.size_bytes = file.unsignedInt("size_bytes", Presence::kRequired, 0, 0, kAnyU64);
      if (!file.ok()) f.fail(file.error());
      r.files.push_back(std::move(info));
    }
  }
  return r;
}

FetchReply decodeFetch(Fields& f, const std::vector<std::string>& binary) {
  FetchReply r;
  r.job_id = f.text("job_id", TextRule::kName);
  r.file = f.text("file", TextRule::kFileName);
  r.offset = f.unsignedInt("offset", Presence::kRequired, 0, 0, kAnyU64);
  const std::uint64_t size = f.unsignedInt("size_bytes", Presence::kRequired, 0, 0, kAnyU64);
  r.total_bytes = f.unsignedInt("total_bytes", Presence::kRequired, 0, 0, kAnyU64);
  r.eof = f.boolean("eof", Presence::kRequired);
  if (!f.ok()) return r;
  if (binary.size() != 1) {
    f.fail(makeError(ErrorCode::kBadEnvelope, "",
                     "a fetch reply carries exactly one binary frame; got " + std::to_string(binary.size())));
  } else if (binary[0].size() != size) {
    f.fail(makeError(
        ErrorCode::kInvalidArgument, "/size_bytes",
        "says " + std::to_string(size) + " bytes; the binary frame has " + std::to_string(binary[0].size())));
  } else if (r.offset > r.total_bytes || size > r.total_bytes - r.offset) {
    f.fail(makeError(ErrorCode::kOutOfRange, "/size_bytes",
                     "offset + size_bytes = " + std::to_string(r.offset) + " + " + std::to_string(size) +
                         " is past total_bytes = " + std::to_string(r.total_bytes)));
  } else if (r.eof != (r.offset + size == r.total_bytes)) {
    f.fail(makeError(ErrorCode::kInvalidArgument, "/eof",
                     "eof must be true exactly when offset + size_bytes == total_bytes"));
  } else {
    r.chunk = binary[0];
  }
  return r;
}

ProgressEvent decodeEvent(Fields& f) {
  ProgressEvent e;
  e.job_id = f.text("job_id", TextRule::kName);
  e.seq = f.unsignedInt("seq", Presence::kRequired, 0, 0, kAnyU64);
  e.at_ms = f.timestamp("at");
  const std::string kind = f.text("kind", TextRule::kAny);
  if (f.ok()) {
    if (kind == kEventKindNames[0]) {
      e.kind = EventKind::kState;
    } else if (kind == kEventKindNames[1]) {
      e.kind = EventKind::kProgress;
    } else {
      f.fail(makeError(ErrorCode::kOutOfRange, "/kind",
                       detail::quoteBytes(kind) + " is not an event kind; allowed state, progress"));
    }
  }
  e.state = readState(f, "state");
  e.progress = decodeProgress(f, "progress");
  e.error = f.optText("error", TextRule::kAny);
  return e;
}

Error decodeError(Fields& f) {
  Error e;
  const Json* obj = f.object("error", Presence::kRequired);
  if (!obj) return e;
  Fields g(*obj, "/error");
  const std::string code = g.text("code", TextRule::kAny);
  e.message = g.text("message", TextRule::kAny);
  e.path = g.optText("path", TextRule::kAny).value_or("");
  if (!g.ok()) {
    f.fail(g.error());
    return e;
  }
  std::optional<ErrorCode> known = errorCodeFromName(code);
  e.code = known.value_or(ErrorCode::kInternal);
  if (!known) e.message = "[" + code + "] " + e.message;
  return e;
}

ReplyBody decodeOkBody(RequestType type, Fields& f, const std::vector<std::string>& binary) {
  switch (type) {
    case RequestType::kHello:
      return decodeHello(f);
    case RequestType::kSubmit: {
      SubmitReply r;
      r.job = readJob(f, "job");
      r.duplicate = f.boolean("duplicate", Presence::kRequired);
      return r;
    }
    case RequestType::kSweep:
      return decodeSweep(f);
    case RequestType::kStatus:
      return StatusReply{readJob(f, "job")};
    case RequestType::kList: {
      ListReply r;
      r.jobs = readJobs(f, "jobs");
      r.next_cursor = f.optText("next_cursor", TextRule::kToken);
      return r;
    }
    case RequestType::kWatch:
      return WatchReply{readJob(f, "job")};
    case RequestType::kCancel:
      return CancelReply{readJobs(f, "jobs")};
    case RequestType::kResult:
      return decodeResult(f);
    case RequestType::kFetch:
      return decodeFetch(f, binary);
    case RequestType::kPing:
      return PingReply{f.timestamp("server_time")};
  }
  return PingReply{};
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Job records

Json encodeJobStatus(const JobStatus& job) {
  return Json{{"job_id", job.job_id},
              {"user", job.user},
              {"state", jobStateName(job.state)},
              {"sweep_id", optionalText(job.sweep_id)},
              {"sweep_point", job.sweep_point.is_object() ? job.sweep_point : Json(nullptr)},
              {"created_at", formatTimestamp(job.created_at_ms)},
              {"started_at", optionalTime(job.started_at_ms)},
              {"finished_at", optionalTime(job.finished_at_ms)},
              {"attempts", job.attempts},
              {"seq", job.seq},
              {"progress", encodeProgress(job.progress)},
              {"error", optionalText(job.error)}};
}

Result<JobStatus> decodeJobStatus(const Json& json, const std::string& path) {
  if (std::optional<Error> e = detail::requireObject(json, path)) return *e;
  Fields f(json, path);
  JobStatus job;
  job.job_id = f.text("job_id", TextRule::kName);
  job.user = f.text("user", TextRule::kName);
  job.state = readState(f, "state");
  job.sweep_id = f.optText("sweep_id", TextRule::kName);
  if (const Json* point = f.object("sweep_point", Presence::kOptional)) job.sweep_point = *point;
  job.created_at_ms = f.timestamp("created_at");
  job.started_at_ms = f.optTimestamp("started_at");
  job.finished_at_ms = f.optTimestamp("finished_at");
  job.attempts = f.signedInt("attempts", Presence::kRequired, 0, 0, kAnyI64);
  job.seq = f.unsignedInt("seq", Presence::kRequired, 0, 0, kAnyU64);
  job.progress = decodeProgress(f, "progress");
  job.error = f.optText("error", TextRule::kAny);
  if (!f.ok()) return f.error();
  return job;
}

// ---------------------------------------------------------------------------------------------------
// Replies

std::optional<ErrorCode> errorCodeFromName(std::string_view name) {
  for (ErrorCode c : kAllErrorCodes) {
    if (errorCodeName(c) == name) return c;
  }
  return std::nullopt;
}

bool isRetryable(ErrorCode code) { return code == ErrorCode::kUnavailable; }

std::string_view replyTypeName(const Reply& reply) {
  if (std::holds_alternative<Error>(reply.body)) return kErrorType;
  if (std::holds_alternative<ProgressEvent>(reply.body)) return kEventType;
  return requestTypeName(static_cast<RequestType>(reply.body.index()));
}

Reply errorReply(std::string request_id, Error error) {
  return Reply{std::move(request_id), std::move(error)};
}

Json encodeReply(const Reply& reply) {
  Json j = std::visit([](const auto& body) { return encodeBody(body); }, reply.body);
  j["type"] = replyTypeName(reply);
  j["request_id"] = reply.request_id;
  j["ok"] = reply.ok();
  return j;
}

Result<Reply> decodeReply(const Json& body, const std::vector<std::string>& binary) {
  if (std::optional<Error> e = detail::requireObject(body, "")) {
    e->message += " as the reply";
    return *e;
  }
  Fields f(body, "");
  const std::string type = f.text("type", TextRule::kAny);
  Reply reply;
  reply.request_id = f.text("request_id", TextRule::kAny);
  const bool ok = f.boolean("ok", Presence::kRequired);
  if (!f.ok()) return f.error();
  if (!ok) {
    reply.body = decodeError(f);
  } else if (type == kEventType) {
    reply.body = decodeEvent(f);
  } else if (std::optional<RequestType> t = requestTypeFromName(type)) {
    reply.body = decodeOkBody(*t, f, binary);
  } else {
    return makeError(ErrorCode::kUnknownRequest, "/type",
                     "unknown reply type " + detail::quoteBytes(type) + " with ok = true");
  }
  if (!f.ok()) return f.error();
  return reply;
}

Frames encodeReplyFrames(const Reply& reply) {
  std::vector<std::string> binary;
  if (const auto* fetch = std::get_if<FetchReply>(&reply.body)) binary.push_back(fetch->chunk);
  return encodeEnvelope(encodeReply(reply), std::move(binary));
}

Result<Reply> decodeReplyFrames(const Frames& frames, std::size_t max_message_bytes) {
  Result<Envelope> env = decodeEnvelope(frames, max_message_bytes);
  if (!env) return env.error();
  return decodeReply(env->body, env->binary);
}

}  // namespace runout::proto
