// The private protocol between runoutd and its runout-worker processes. A worker connects a DEALER
// (its routing id left to ZeroMQ, so no other peer can take it first) to the server's worker ROUTER;
// every message is two frames: kWorkerSignature, then one JSON object. Every worker message carries
// "token", the attempt's secret (worker_auth.h); the server drops a message whose token is wrong.
//
// encodeWorkerMessage / decodeWorkerMessage are the pair for worker -> server, encodeWorkerCommand /
// decodeWorkerCommand for server -> worker; both sides use them, so the format lives here only (a round
// trip of every kind is tested in tests/server/test_worker_protocol.cpp).
//
//   worker -> server  {"type":"ready",    "job_id", "attempt", "token", "pid", "host"}
//                     {"type":"progress", "job_id", "attempt", "fraction", "time_s", "kinetic_energy_J",
//                                         "eta_s" (null when unknown), "steps", and optionally "phase",
//                                         "phase_fraction", "phase_eta_s", "phase_time_s", "phase_estimate"
//                                         (PROTOCOL.md 5.11; names outside its lists are dropped)}
//                     {"type":"done",     "job_id", "attempt", "status", "message", "summary" (object or
//                     null), and from a remote worker "files" (the names it uploaded)}
//   remote worker     {"type":"chunk",    "job_id", "attempt", "file", "offset", "sha256"} + a third frame:
//                                         the bytes [offset, offset + size) of the file
//                     {"type":"file_end", "job_id", "attempt", "file", "size", "sha256"} (of the whole file)
//   server -> worker  {"type":"cancel"} (remote_protocol.h: what a remote worker is sent besides)
//
// "status" of done is the engine's run status ("at_rest", "time_limit", "cancelled", "failed") or
// "error" when no run happened (the config did not decode, a file could not be written).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "proto/messages.h"

namespace runout::runoutd {

/// Frame 0 of every worker message.
inline constexpr std::string_view kWorkerSignature = "RUNOUTW1";

/// The key of one job attempt, "<job_id>/<attempt>", so a message from an older attempt of the same job
/// is never taken for the current one.
std::string workerIdentity(std::string_view job_id, std::int64_t attempt);

/// A decoded worker message.
struct WorkerMessage {
  enum class Kind { kReady, kProgress, kDone, kChunk, kFileEnd } kind = Kind::kReady;
  std::string job_id;
  std::int64_t attempt = 0;
  std::string token;                 ///< the attempt's secret as the sender gave it ("" when absent)
  std::int64_t pid = 0;              ///< kReady: the worker's process id on its host
  std::string host;                  ///< kReady: the worker's host name ("" when not given)
  std::int64_t steps = 0;            ///< kProgress: engine steps taken
  proto::Progress progress;          ///< kProgress
  std::string status;                ///< kDone
  std::string message;               ///< kDone: the run's message or the error
  nlohmann::json summary = nullptr;  ///< kDone: summary.json as written, or null
  std::vector<std::string> files;    ///< kDone of a remote worker: the files it uploaded
  std::string file;                  ///< kChunk, kFileEnd: the file's name in the job folder
  std::uint64_t offset = 0;          ///< kChunk: where the bytes start
  std::uint64_t size = 0;            ///< kFileEnd: the file's size [bytes]
  std::string sha256;                ///< kChunk: of the chunk's bytes; kFileEnd: of the whole file
  std::string data;                  ///< kChunk: the bytes (the message's own frame, not in the JSON)
};

/// Parses the JSON frame of a worker message; nullopt for anything malformed (the server drops it).
std::optional<WorkerMessage> decodeWorkerMessage(std::string_view json_frame);

/// The JSON frame of a worker message (the inverse of decodeWorkerMessage for every field it keeps;
/// invalid UTF-8 in a message is replaced, never thrown on).
std::string encodeWorkerMessage(const WorkerMessage& message);

/// What the server tells a worker.
enum class WorkerCommand {
  kCancel,  ///< stop at the next progress check and report "cancelled"
};

/// The JSON frame of a server -> worker command.
std::string encodeWorkerCommand(WorkerCommand command);

/// Parses a server -> worker frame; nullopt for anything else (the worker ignores it).
std::optional<WorkerCommand> decodeWorkerCommand(std::string_view json_frame);

}  // namespace runout::runoutd
