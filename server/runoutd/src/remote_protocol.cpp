#include "server/runoutd/remote_protocol.h"

#include <sodium.h>

#include <nlohmann/json.hpp>

#include "shared/base/hex.h"

namespace runout::runoutd {

namespace {

using nlohmann::json;

std::string str(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

std::uint64_t u64(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number_unsigned() ? it->get<std::uint64_t>() : 0;
}

std::int64_t i64(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number_integer() ? it->get<std::int64_t>() : 0;
}

double num(const json& j, const char* key, double fallback) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

bool flag(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_boolean() && it->get<bool>();
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

std::optional<RemoteControl> decodeRemoteControl(std::string_view json_frame) {
  const json j = json::parse(json_frame, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return std::nullopt;
  const std::string t = str(j, "type");
  RemoteControl m;
  if (t == "hello") {
    m.kind = RemoteControl::Kind::kHello;
  } else if (t == "heartbeat") {
    m.kind = RemoteControl::Kind::kHeartbeat;
  } else if (t == "bye") {
    m.kind = RemoteControl::Kind::kBye;
  } else if (t == "reject") {
    m.kind = RemoteControl::Kind::kReject;
  } else {
    return std::nullopt;
  }
  m.session = str(j, "session");
  m.session_secret = str(j, "session_secret");
  m.name = str(j, "name").substr(0, 128);
  const std::int64_t cores = i64(j, "cores");
  m.cores = cores >= 1 && cores <= 4096 ? static_cast<int>(cores) : 0;
  if (m.kind == RemoteControl::Kind::kHello && m.cores == 0) return std::nullopt;
  if (const auto r = j.find("running"); r != j.end() && r->is_array()) {
    // A worker holds at most one attempt per core; more names than that are not believed.
    if (r->size() > 4096) return std::nullopt;
    for (const auto& id : *r) {
      if (!id.is_string()) return std::nullopt;
      m.running.push_back(id.get<std::string>());
    }
  }
  m.job_id = str(j, "job_id");
  m.attempt = i64(j, "attempt");
  m.message = str(j, "message").substr(0, 1024);
  return m;
}

std::string encodeRemoteControl(const RemoteControl& m) {
  json j = {{"session", m.session}, {"session_secret", m.session_secret}};
  switch (m.kind) {
    case RemoteControl::Kind::kHello:
      j["type"] = "hello";
      j["name"] = m.name;
      j["cores"] = m.cores;
      j["running"] = m.running;
      break;
    case RemoteControl::Kind::kHeartbeat:
      j["type"] = "heartbeat";
      j["running"] = m.running;
      break;
    case RemoteControl::Kind::kBye:
      j["type"] = "bye";
      break;
    case RemoteControl::Kind::kReject:
      j["type"] = "reject";
      j["job_id"] = m.job_id;
      j["attempt"] = m.attempt;
      j["message"] = m.message;
      break;
  }
  return dump(j);
}

std::string encodeServerMessage(const ServerMessage& m) {
  json j;
  switch (m.kind) {
    case ServerMessage::Kind::kWelcome:
      j = {{"type", "welcome"},    {"session", m.session},         {"session_secret", m.session_secret},
           {"resumed", m.resumed}, {"heartbeat_s", m.heartbeat_s}, {"max_chunk_bytes", m.max_chunk_bytes}};
      break;
    case ServerMessage::Kind::kAssign:
      j = {{"type", "assign"},
           {"job_id", m.job_id},
           {"attempt", m.attempt},
           {"token", m.token},
           {"config", m.config},
           {"threads", m.threads},
           {"progress_interval_s", m.progress_interval_s},
           {"max_files", m.max_files},
           {"max_output_bytes", m.max_output_bytes},
           {"max_wall_s", m.max_wall_s}};
      break;
    case ServerMessage::Kind::kAck:
      j = {{"type", "ack"},      {"job_id", m.job_id},       {"attempt", m.attempt}, {"file", m.file},
           {"offset", m.offset}, {"committed", m.committed}, {"done", m.done}};
      break;
    case ServerMessage::Kind::kCancel:
      j = {{"type", "cancel"}, {"job_id", m.job_id}, {"attempt", m.attempt}};
      break;
    case ServerMessage::Kind::kRefused:
      j = {{"type", "refused"}, {"job_id", m.job_id}, {"attempt", m.attempt}, {"message", m.message}};
      break;
  }
  return dump(j);
}

std::optional<ServerMessage> decodeServerMessage(std::string_view json_frame) {
  const json j = json::parse(json_frame, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return std::nullopt;
  const std::string t = str(j, "type");
  ServerMessage m;
  if (t == "welcome") {
    m.kind = ServerMessage::Kind::kWelcome;
  } else if (t == "assign") {
    m.kind = ServerMessage::Kind::kAssign;
  } else if (t == "ack") {
    m.kind = ServerMessage::Kind::kAck;
  } else if (t == "cancel") {
    m.kind = ServerMessage::Kind::kCancel;
  } else if (t == "refused") {
    m.kind = ServerMessage::Kind::kRefused;
  } else {
    return std::nullopt;
  }
  m.session = str(j, "session");
  m.session_secret = str(j, "session_secret");
  m.resumed = flag(j, "resumed");
  m.heartbeat_s = num(j, "heartbeat_s", 10);
  m.max_chunk_bytes = u64(j, "max_chunk_bytes");
  m.job_id = str(j, "job_id");
  m.attempt = i64(j, "attempt");
  m.token = str(j, "token");
  m.config = str(j, "config");
  m.threads = static_cast<int>(i64(j, "threads"));
  m.progress_interval_s = num(j, "progress_interval_s", 1);
  m.max_files = u64(j, "max_files");
  m.max_output_bytes = u64(j, "max_output_bytes");
  m.max_wall_s = num(j, "max_wall_s", 0);
  m.file = str(j, "file");
  m.offset = u64(j, "offset");
  m.committed = flag(j, "committed");
  m.done = flag(j, "done");
  m.message = str(j, "message");
  if (m.kind == ServerMessage::Kind::kAssign && (m.job_id.empty() || m.token.empty() || m.threads < 1)) {
    return std::nullopt;
  }
  return m;
}

bool isUploadableName(std::string_view name) {
  if (name.empty() || name.size() > 128 || name.front() == '.' || name == "manifest.json") return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

std::string sha256Hex(std::string_view data) {
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256(digest, reinterpret_cast<const unsigned char*>(data.data()), data.size());
  return toHex(digest);
}

}  // namespace runout::runoutd
