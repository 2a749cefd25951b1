// The messages of the client protocol: requests, replies, the job status record, progress events and
// parameter sweeps, with their JSON codecs. proto/PROTOCOL.md documents every field with its unit and
// examples; proto/schemas/ holds the JSON Schemas of the same bodies.
//
// Requests are decoded strictly (an unknown field is an error, so a typo never silently does nothing);
// replies leniently (a client ignores reply fields it does not know, so a server may add some within
// one protocol version). Every decoder reports the first error only, with a JSON path, in a fixed order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "proto/column_config.h"
#include "proto/envelope.h"
#include "proto/job_state.h"
#include "shared/base/status.h"

namespace runout::proto {

/// The JSON value type of every message body.
using Json = nlohmann::json;

// ---------------------------------------------------------------------------------------------------
// Limits of the protocol (a server may configure lower ones and announces them in its hello reply)

/// Most points a sweep may expand to.
inline constexpr std::size_t kMaxSweepPoints = 1000;
/// Largest fetch chunk a client may ask for [bytes] (4 MiB).
inline constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{4} << 20;
/// Fetch chunk size when the request does not name one [bytes] (1 MiB).
inline constexpr std::uint64_t kDefaultChunkBytes = std::uint64_t{1} << 20;
/// Most jobs one list reply holds, and the default.
inline constexpr std::int64_t kMaxListLimit = 1000;
inline constexpr std::int64_t kDefaultListLimit = 100;

// ---------------------------------------------------------------------------------------------------
// Time

/// A point in time: milliseconds since the Unix epoch, UTC (leap seconds ignored, as POSIX time).
/// On the wire an ISO-8601 UTC string, "2026-12-13T16:43:55.123Z".
using UnixMillis = std::int64_t;

/// "YYYY-MM-DDTHH:MM:SS.sssZ" (always with milliseconds).
std::string formatTimestamp(UnixMillis t_ms);
/// Reads "YYYY-MM-DDTHH:MM:SSZ" with an optional fraction of 1-9 digits (kept to the millisecond);
/// anything else (time zones other than Z, missing seconds) is invalid_argument.
Result<UnixMillis> parseTimestamp(std::string_view text);

// ---------------------------------------------------------------------------------------------------
// Jobs

// JobState, its names and transitions: proto/job_state.h.

/// How far a job has got. JSON object "progress".
struct Progress {
  double fraction = 0.0;          ///< share of the run done, [0, 1] (simulated time over its bound)
  double time_s = 0.0;            ///< simulated time reached [s], >= 0
  double kinetic_energy_J = 0.0;  ///< kinetic energy of all grains [J], >= 0
  std::optional<double> eta_s;    ///< estimated wall time to completion [s], >= 0; null when unknown
  /// The phase the worker last reported: "building", "settling", "collapsing", "analysing"; nullopt when
  /// none was reported (PENDING, finished, an older worker). The phase_* fields below are written only with
  /// a phase: they are additive fields of protocol 1 (PROTOCOL.md 5.11), so older clients never see them.
  std::optional<std::string> phase;
  std::optional<double> phase_fraction;       ///< share of the phase done, [0, 1]; null when unknown
  std::optional<double> phase_eta_s;          ///< estimated wall time to the phase's end [s]; null: unknown
  std::optional<double> phase_time_s;         ///< simulated time spent in the phase [s], >= 0
  std::optional<std::string> phase_estimate;  ///< how phase_fraction was estimated (PROTOCOL.md 5.11)
};

/// One job as the server knows it. JSON object (the "job" of status, submit, watch replies).
struct JobStatus {
  std::string job_id;                        ///< server-assigned id, a name (1-64 of [A-Za-z0-9._-])
  std::string user;                          ///< the submitter, who owns the job
  JobState state = JobState::kPending;       ///< where it is in its life (PROTOCOL.md 8)
  std::optional<std::string> sweep_id;       ///< the sweep it belongs to; null for a plain submit
  Json sweep_point = nullptr;                ///< its grid coordinates {"mu_p": 0.4, ...}; null if none
  UnixMillis created_at_ms = 0;              ///< JSON "created_at": when it was accepted
  std::optional<UnixMillis> started_at_ms;   ///< JSON "started_at": its last attempt started; null
  std::optional<UnixMillis> finished_at_ms;  ///< JSON "finished_at": it reached a terminal state; null
  std::int64_t attempts = 0;                 ///< attempts started so far (a requeue starts another), >= 0
  /// the job's event sequence number: bumped by every state change and progress event, so a status
  /// and a watch stream can be compared (PROTOCOL.md 5.6), >= 0
  std::uint64_t seq = 0;
  Progress progress;
  std::optional<std::string> error;  ///< why it FAILED; null otherwise
};

/// The JSON object of a job record (absent values as null, times as ISO-8601 text).
Json encodeJobStatus(const JobStatus& job);
/// Decodes a job record; errors are rooted at `path` ("/job").
Result<JobStatus> decodeJobStatus(const Json& json, const std::string& path = "");

// ---------------------------------------------------------------------------------------------------
// Sweeps

/// A parameter grid: each ColumnConfig key (schema excepted) maps to the values it takes, at least one
/// each. Keys are kept in byte order (a std::map), which fixes the expansion order.
using SweepGrid = std::map<std::string, std::vector<Json>>;

/// One point of an expanded sweep.
struct SweepPoint {
  std::size_t index = 0;  ///< position in expansion order, from 0
  Json point;             ///< {axis key: value} of this point, e.g. {"R_i_over_d": 5, "alpha": 2}
  ColumnConfig config;    ///< the base with the point applied, validated
};

/// The cartesian product of `grid` over `base` (a ColumnConfig JSON object, possibly incomplete: the
/// grid may supply required keys). Axes are taken in key order and the last axis varies fastest, like
/// nested loops. An axis replaces the base's key and its alternative (R_i_over_d replaces R_i_m and
/// the reverse; alpha and H_i_m likewise). Every point is checked with decodeColumnConfig. Errors are
/// paths into a sweep request body: "/grid" (no axes; more than max_points), "/grid/<key>" (empty
/// axis, unknown key, schema), "/grid/<key>/<j>" (a value repeated, or the value at fault in a point),
/// "/base/<key>" (a base value at fault in a point); a point's error message begins with
/// "grid point <i> {coordinates}: ".
Result<std::vector<SweepPoint>> expandSweep(const Json& base, const SweepGrid& grid,
                                            std::size_t max_points = kMaxSweepPoints);

/// The "seed" axis of n replicates per point (`runout sweep --seeds N`): base_seed + k for k = 0 .. n - 1,
/// base_seed the base config's "seed" when it has one, else ColumnConfig's default (1). Errors:
/// n < 1 or n > kMaxSweepPoints (out_of_range, "/seeds"); a base seed that is not an unsigned integer
/// (wrong_type, "/base/seed"); base_seed + n - 1 past 2^64 - 1 (out_of_range, "/seeds").
Result<std::vector<Json>> replicateSeeds(const Json& base, std::int64_t n);

/// Which point a sweep job replicates: its grid point without "seed", as compact JSON with sorted keys
/// (jobs with equal values are replicates of one point). A point that is not an object gives its dump.
std::string replicateOf(const Json& point);

// ---------------------------------------------------------------------------------------------------
// Requests (client -> server). Every request has "type", "request_id" and "user".

/// The request types, in the order of RequestBody's alternatives. JSON "type": the lower-case name.
enum class RequestType { kHello, kSubmit, kSweep, kStatus, kList, kWatch, kCancel, kResult, kFetch, kPing };

/// "hello", "submit", ...
std::string_view requestTypeName(RequestType type);
std::optional<RequestType> requestTypeFromName(std::string_view name);

/// Opens a session: versions and the user; the reply carries the server's limits.
struct HelloRequest {
  std::int64_t protocol_version = kProtocolVersion;  ///< the client's major protocol version, >= 1
  std::string client_version;                        ///< free text, e.g. "runout-cli 0.1.0"; may be ""
};

/// One job. A repeated idempotency_key (same user, same config) gets the first job back.
struct SubmitRequest {
  ColumnConfig config;          ///< JSON "config": a column config object (docs/config.md)
  std::string idempotency_key;  ///< a token (1-128 printable ASCII, no space), unique per user
};

/// Many jobs under one sweep id: the cartesian product of `grid` over `base` (see expandSweep).
struct SweepRequest {
  Json base = Json::object();  ///< ColumnConfig JSON object, possibly incomplete
  SweepGrid grid;              ///< JSON object {key: [values]}
  std::string idempotency_key;
};

/// The status of one job.
struct StatusRequest {
  std::string job_id;
};

/// The requester's jobs, newest first, optionally filtered; all filters must match.
struct ListRequest {
  std::vector<JobState> states;            ///< only jobs in one of these states; empty: any
  std::optional<std::string> sweep_id;     ///< only jobs of this sweep
  std::optional<std::string> owner;        ///< whose jobs; absent: the requester (others: admins only)
  std::int64_t limit = kDefaultListLimit;  ///< most jobs in the reply, [1, kMaxListLimit]
  std::optional<std::string> cursor;       ///< the previous reply's next_cursor, to read on
};

/// A status snapshot now, then a progress event each time the job changes, until it is terminal.
struct WatchRequest {
  std::string job_id;
};

/// Cancels one job or every unfinished job of a sweep: exactly one of the two.
struct CancelRequest {
  std::optional<std::string> job_id;
  std::optional<std::string> sweep_id;
};

/// The summary (summary.json) of a COMPLETED job, and its file list.
struct ResultRequest {
  std::string job_id;
};

/// One chunk of one of a job's files. The client asks for the next chunk after it has received one.
struct FetchRequest {
  std::string job_id;
  std::string file;                              ///< a name from the result's file list
  std::uint64_t offset = 0;                      ///< first byte to send [bytes], <= the file size
  std::uint64_t max_bytes = kDefaultChunkBytes;  ///< chunk size asked for [bytes], [1, kMaxChunkBytes]
};

/// Liveness check.
struct PingRequest {};

/// One body per request type, in RequestType order.
using RequestBody = std::variant<HelloRequest, SubmitRequest, SweepRequest, StatusRequest, ListRequest,
                                 WatchRequest, CancelRequest, ResultRequest, FetchRequest, PingRequest>;

/// A request: the common fields and one body, whose alternative is the type.
struct Request {
  std::string request_id;  ///< the client's id for this request, echoed in the reply (a token)
  std::string user;        ///< who asks: a name; must be the authenticated user (PROTOCOL.md, "Users")
  RequestBody body;

  RequestType type() const { return static_cast<RequestType>(body.index()); }
};

/// The JSON body of a request (a submit's config in its canonical form).
Json encodeRequest(const Request& request);

/// Checks, in order: body an object; "type" present, a string, known (else unknown_request at /type);
/// no unknown field; request_id; user; then the type's fields in the order of its struct (a submit's
/// config with decodeColumnConfig, errors under /config; a sweep's points with expandSweep).
Result<Request> decodeRequest(const Json& body);

/// decodeEnvelope, then "requests carry no binary frames" (bad_envelope), then decodeRequest.
Result<Request> decodeRequestFrames(const Frames& frames,
                                    std::size_t max_message_bytes = kDefaultMaxMessageBytes);

/// The frames of a request: the signature and the JSON body.
Frames encodeRequestFrames(const Request& request);

/// The request_id of a body that may not decode, for its error reply: "" when absent or not a string.
std::string peekRequestId(const Json& body);

// ---------------------------------------------------------------------------------------------------
// Replies (server -> client). Every reply has "type", "request_id" and "ok".

/// What the server says to whom it serves: its limits.
struct ServerLimits {
  std::uint64_t max_message_bytes = kDefaultMaxMessageBytes;  ///< largest message it reads [bytes]
  std::uint64_t max_chunk_bytes = kMaxChunkBytes;             ///< largest fetch chunk [bytes]
  std::uint64_t max_sweep_points = kMaxSweepPoints;           ///< most points per sweep
  std::int64_t max_list_limit = kMaxListLimit;                ///< most jobs per list reply
};

/// Reply to hello.
struct HelloReply {
  std::int64_t protocol_version = kProtocolVersion;  ///< the server's major protocol version
  std::string server_version;                        ///< free text, e.g. "runoutd 0.1.0"
  std::string user;                                  ///< the user the server serves this client as
  ServerLimits limits;
};

/// Reply to submit.
struct SubmitReply {
  JobStatus job;           ///< the job, as now
  bool duplicate = false;  ///< true when the idempotency key had been used: the first job, no new one
};

/// One job of a sweep.
struct SweepJob {
  std::string job_id;
  Json point;  ///< its grid coordinates
};

/// Reply to sweep.
struct SweepReply {
  std::string sweep_id;
  std::vector<SweepJob> jobs;  ///< in expansion order
  bool duplicate = false;      ///< true when the idempotency key had been used
};

/// Reply to status.
struct StatusReply {
  JobStatus job;
};

/// Reply to list: one page of jobs.
struct ListReply {
  std::vector<JobStatus> jobs;             ///< newest first (created_at, then job_id, descending)
  std::optional<std::string> next_cursor;  ///< ask again with this to read on; null: no more
};

/// The snapshot that starts a watch; events follow with the same request_id.
struct WatchReply {
  JobStatus job;
};

/// What changed in an event.
enum class EventKind {
  kState,     ///< "state": the job changed state (never throttled)
  kProgress,  ///< "progress": the job advanced (at most 2 per second per job)
};

/// One change of a watched job, pushed after the watch reply with the watch's request_id.
struct ProgressEvent {
  std::string job_id;
  std::uint64_t seq = 0;  ///< the job's sequence number after this change; one more than the last
  UnixMillis at_ms = 0;   ///< JSON "at": when it happened
  EventKind kind = EventKind::kProgress;
  JobState state = JobState::kRunning;  ///< the state after the change
  Progress progress;
  std::optional<std::string> error;  ///< with a change to FAILED: why
};

/// Reply to cancel.
struct CancelReply {
  std::vector<JobStatus> jobs;  ///< every job the request named, as now (one for a job id)
};

/// A file of a job's result folder.
struct FileInfo {
  std::string name;              ///< a file name (no folders), for fetch
  std::uint64_t size_bytes = 0;  ///< [bytes]
};

/// Reply to result.
struct ResultReply {
  std::string job_id;
  Json summary = Json::object();  ///< the contents of the job's summary.json (README.md, "Outputs")
  std::vector<FileInfo> files;    ///< what fetch can send, by name
};

/// One chunk; the bytes travel in the envelope's single binary frame, not in the JSON.
struct FetchReply {
  std::string job_id;
  std::string file;
  std::uint64_t offset = 0;       ///< where this chunk starts in the file [bytes]
  std::uint64_t total_bytes = 0;  ///< the file's size [bytes]
  bool eof = false;               ///< offset + chunk size == total_bytes
  std::string chunk;              ///< the bytes; JSON "size_bytes" gives their count
};

/// Reply to ping.
struct PingReply {
  UnixMillis server_time_ms = 0;  ///< JSON "server_time"
};

/// An ok reply (one per request type), an event, or an error.
using ReplyBody = std::variant<HelloReply, SubmitReply, SweepReply, StatusReply, ListReply, WatchReply,
                               CancelReply, ResultReply, FetchReply, PingReply, ProgressEvent, Error>;

/// A reply. JSON "type" is the request's type name for an ok reply, "event" for an event, "error" for
/// an error ({"ok": false, "error": {"code", "message", "path"}}).
struct Reply {
  std::string request_id;  ///< the request's request_id ("" when the request had none readable)
  ReplyBody body;

  bool ok() const { return !std::holds_alternative<Error>(body); }
};

/// "hello", ..., "ping", "event" or "error".
std::string_view replyTypeName(const Reply& reply);

/// The error reply to a request (or to a message that did not decode: pass peekRequestId's id).
Reply errorReply(std::string request_id, Error error);

/// The error code of a stable name ("not_found"), or nullopt.
std::optional<ErrorCode> errorCodeFromName(std::string_view name);

/// Whether a client should retry the same request later (with the same idempotency key): unavailable.
bool isRetryable(ErrorCode code);

/// The JSON body. A FetchReply's chunk is not in it: it goes in the envelope's binary frame.
Json encodeReply(const Reply& reply);

/// Decodes a reply body; `binary` holds the envelope's binary frames (a fetch reply needs exactly one,
/// of size_bytes bytes). Unknown fields are ignored; an unknown error code reads as internal, its name
/// kept in the message.
Result<Reply> decodeReply(const Json& body, const std::vector<std::string>& binary = {});

/// The frames of a reply; a fetch reply's chunk is frame 2.
Frames encodeReplyFrames(const Reply& reply);
/// decodeEnvelope, then decodeReply with the envelope's binary frames.
Result<Reply> decodeReplyFrames(const Frames& frames,
                                std::size_t max_message_bytes = kDefaultMaxMessageBytes);

}  // namespace runout::proto
