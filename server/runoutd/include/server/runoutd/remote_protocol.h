// The remote-worker part of the worker channel (docs/server.md "Remote workers"): a long-lived
// `runout-worker --connect` on another host joins runoutd, announces its cores, is handed attempts,
// streams their progress and uploads their files. The per-attempt messages (ready, progress, done, and
// here chunk and file_end) are WorkerMessage (worker_protocol.h) and carry the attempt's token as for a
// local worker; this file adds the worker's session messages and what the server sends back.
//
//   worker -> server  {"type":"hello",     "session", "session_secret", "name", "cores", "running": [..]}
//                     {"type":"heartbeat", "session", "session_secret", "running": ["<job>/<attempt>", ..]}
//                     {"type":"bye",       "session", "session_secret"}          (leaving: requeue mine)
//                     {"type":"reject",    "session", "session_secret", "job_id", "attempt", "message"}
//   server -> worker  {"type":"welcome",   "session", "session_secret", "resumed", "heartbeat_s",
//                                          "max_chunk_bytes"}
//                     {"type":"assign",    "job_id", "attempt", "token", "config", "threads",
//                                          "progress_interval_s", "max_files", "max_output_bytes",
//                                          "max_wall_s"}
//                     {"type":"ack",       "job_id", "attempt", "file", "offset", "committed", "done"}
//                     {"type":"cancel",    "job_id", "attempt"}
//                     {"type":"refused",   "job_id", "attempt", "message"}   (the server gave the attempt
//                                          up: an upload past a bound, the wall-time limit; stop it and
//                                          send nothing more about it)
//
// Why a session secret beside the CURVE key: ZeroMQ gives a reconnecting DEALER a new routing id, so the
// server needs a proof that a new connection is the same worker (its attempts, half-uploaded files) and
// not another process holding an allowed key; the secret, made by the server at the first hello and
// known only to that worker process, is that proof. The tokens of its attempts follow the session.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace runout::runoutd {

/// A worker's session message.
struct RemoteControl {
  enum class Kind { kHello, kHeartbeat, kBye, kReject } kind = Kind::kHello;
  std::string session;               ///< the id the server gave at welcome ("" in a first hello)
  std::string session_secret;        ///< its secret ("" in a first hello)
  std::string name;                  ///< kHello: the worker's name (its host name unless --name)
  int cores = 0;                     ///< kHello: the cores it offers, [1, 4096]
  std::vector<std::string> running;  ///< kHello, kHeartbeat: workerIdentity of each attempt it holds
  std::string job_id;                ///< kReject
  std::int64_t attempt = 0;          ///< kReject
  std::string message;               ///< kReject: why
};

/// Parses a worker's session message; nullopt for anything else (the server then tries WorkerMessage).
std::optional<RemoteControl> decodeRemoteControl(std::string_view json_frame);

/// The JSON frame of a session message.
std::string encodeRemoteControl(const RemoteControl& message);

/// What the server sends a remote worker.
struct ServerMessage {
  enum class Kind { kWelcome, kAssign, kAck, kCancel, kRefused } kind = Kind::kWelcome;
  // kWelcome
  std::string session, session_secret;
  bool resumed = false;     ///< the session of the hello was known: its attempts go on
  double heartbeat_s = 10;  ///< send a heartbeat this often [s]
  std::uint64_t max_chunk_bytes = 0;
  // kAssign, kAck, kCancel, kRefused
  std::string job_id;
  std::int64_t attempt = 0;
  // kAssign
  std::string token;   ///< the attempt's secret (worker_auth.h)
  std::string config;  ///< the canonical config JSON
  int threads = 1;     ///< cores the job may use on this worker (jobs x threads <= cores)
  double progress_interval_s = 1;
  std::uint64_t max_files = 0, max_output_bytes = 0;
  double max_wall_s =
      0;  ///< --max-job-wall-s: the worker stops the run this long after it took it [s]; 0: none
  // kAck
  std::string file;          ///< the file the ack is about ("" for done)
  std::uint64_t offset = 0;  ///< bytes of it the server holds
  bool committed = false;    ///< the file is complete and its checksum matched
  bool done = false;         ///< the done message was taken: the attempt is over for the worker
  // kRefused
  std::string message;
};

/// The JSON frame of a server message.
std::string encodeServerMessage(const ServerMessage& message);

/// Parses a server message; nullopt for anything malformed (the worker ignores it).
std::optional<ServerMessage> decodeServerMessage(std::string_view json_frame);

/// A file name a worker may upload: 1 to 128 characters of [A-Za-z0-9._-], not starting with '.', and not
/// a name the server writes itself (manifest.json).
bool isUploadableName(std::string_view name);

/// SHA-256 of `data` as 64 lower-case hex digits (libsodium).
std::string sha256Hex(std::string_view data);

}  // namespace runout::runoutd
