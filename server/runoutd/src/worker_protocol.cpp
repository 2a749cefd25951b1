#include "server/runoutd/worker_protocol.h"

#include <algorithm>
#include <limits>

namespace runout::runoutd {

std::string workerIdentity(std::string_view job_id, std::int64_t attempt) {
  return std::string(job_id) + "/" + std::to_string(attempt);
}

std::optional<WorkerMessage> decodeWorkerMessage(std::string_view json_frame) {
  const nlohmann::json j = nlohmann::json::parse(json_frame, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return std::nullopt;
  const auto type = j.find("type");
  const auto job = j.find("job_id");
  const auto attempt = j.find("attempt");
  if (type == j.end() || !type->is_string() || job == j.end() || !job->is_string() || attempt == j.end() ||
      !attempt->is_number_integer()) {
    return std::nullopt;
  }
  WorkerMessage m;
  m.job_id = job->get<std::string>();
  m.attempt = attempt->get<std::int64_t>();
  if (const auto token = j.find("token"); token != j.end() && token->is_string()) {
    m.token = token->get<std::string>();
  }
  const std::string t = type->get<std::string>();
  auto number = [&](const char* key) {
    const auto it = j.find(key);
    return it != j.end() && it->is_number() ? it->get<double>() : 0.0;
  };
  if (t == "ready") {
    m.kind = WorkerMessage::Kind::kReady;
    if (const auto pid = j.find("pid"); pid != j.end() && pid->is_number_integer())
      m.pid = pid->get<std::int64_t>();
    if (const auto host = j.find("host"); host != j.end() && host->is_string())
      m.host = host->get<std::string>();
  } else if (t == "progress") {
    m.kind = WorkerMessage::Kind::kProgress;
    m.progress.fraction = std::clamp(number("fraction"), 0.0, 1.0);
    m.progress.time_s = std::max(0.0, number("time_s"));
    m.progress.kinetic_energy_J = std::max(0.0, number("kinetic_energy_J"));
    if (const auto steps = j.find("steps"); steps != j.end() && steps->is_number_integer()) {
      m.steps = std::max<std::int64_t>(0, steps->get<std::int64_t>());
    }
    if (const auto eta = j.find("eta_s"); eta != j.end() && eta->is_number()) {
      m.progress.eta_s = std::max(0.0, eta->get<double>());
    }
    // The phase fields (PROTOCOL.md 5.11) are optional: an older worker sends none.
    auto optNumber = [&](const char* key, double hi) -> std::optional<double> {
      const auto it = j.find(key);
      if (it == j.end() || !it->is_number()) return std::nullopt;
      return std::clamp(it->get<double>(), 0.0, hi);
    };
    auto knownName = [&](const char* key, std::initializer_list<std::string_view> allowed) {
      const auto it = j.find(key);
      std::optional<std::string> out;
      if (it == j.end() || !it->is_string()) return out;
      const std::string v = it->get<std::string>();
      if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) out = v;
      return out;
    };
    m.progress.phase = knownName("phase", {"building", "settling", "collapsing", "analysing"});
    if (m.progress.phase) {
      constexpr double kInf = std::numeric_limits<double>::infinity();
      m.progress.phase_fraction = optNumber("phase_fraction", 1.0);
      m.progress.phase_eta_s = optNumber("phase_eta_s", kInf);
      m.progress.phase_time_s = optNumber("phase_time_s", kInf).value_or(0.0);
      m.progress.phase_estimate = knownName(
          "phase_estimate", {"none", "steps", "free_fall", "ke_decay", "stop_hold", "time_limit", "outputs"});
    }
  } else if (t == "done") {
    m.kind = WorkerMessage::Kind::kDone;
    const auto status = j.find("status");
    if (status == j.end() || !status->is_string()) return std::nullopt;
    m.status = status->get<std::string>();
    if (const auto msg = j.find("message"); msg != j.end() && msg->is_string())
      m.message = msg->get<std::string>();
    if (const auto s = j.find("summary"); s != j.end() && s->is_object()) m.summary = *s;
    if (const auto f = j.find("files"); f != j.end() && f->is_array()) {
      for (const auto& name : *f) {
        if (!name.is_string()) return std::nullopt;
        m.files.push_back(name.get<std::string>());
      }
    }
  } else if (t == "chunk" || t == "file_end") {
    m.kind = t == "chunk" ? WorkerMessage::Kind::kChunk : WorkerMessage::Kind::kFileEnd;
    const auto file = j.find("file");
    const auto sha = j.find("sha256");
    const auto at = j.find(t == "chunk" ? "offset" : "size");
    if (file == j.end() || !file->is_string() || sha == j.end() || !sha->is_string() || at == j.end() ||
        !at->is_number_unsigned()) {
      return std::nullopt;
    }
    m.file = file->get<std::string>();
    m.sha256 = sha->get<std::string>();
    (t == "chunk" ? m.offset : m.size) = at->get<std::uint64_t>();
  } else {
    return std::nullopt;
  }
  return m;
}

std::string encodeWorkerMessage(const WorkerMessage& m) {
  using nlohmann::json;
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  json j = {{"job_id", m.job_id}, {"attempt", m.attempt}, {"token", m.token}};
  switch (m.kind) {
    case WorkerMessage::Kind::kReady:
      j["type"] = "ready";
      j["pid"] = m.pid;
      j["host"] = m.host;
      break;
    case WorkerMessage::Kind::kProgress: {
      const proto::Progress& p = m.progress;
      j["type"] = "progress";
      j["fraction"] = p.fraction;
      j["time_s"] = p.time_s;
      j["kinetic_energy_J"] = p.kinetic_energy_J;
      j["steps"] = m.steps;
      j["eta_s"] = opt(p.eta_s);
      if (p.phase) {
        j["phase"] = *p.phase;
        j["phase_fraction"] = opt(p.phase_fraction);
        j["phase_eta_s"] = opt(p.phase_eta_s);
        j["phase_time_s"] = p.phase_time_s.value_or(0.0);
        if (p.phase_estimate) j["phase_estimate"] = *p.phase_estimate;
      }
      break;
    }
    case WorkerMessage::Kind::kDone:
      j["type"] = "done";
      j["status"] = m.status;
      j["message"] = m.message;
      j["summary"] = m.summary.is_object() ? m.summary : json(nullptr);
      if (!m.files.empty()) j["files"] = m.files;
      break;
    case WorkerMessage::Kind::kChunk:
      j["type"] = "chunk";
      j["file"] = m.file;
      j["offset"] = m.offset;
      j["sha256"] = m.sha256;
      break;
    case WorkerMessage::Kind::kFileEnd:
      j["type"] = "file_end";
      j["file"] = m.file;
      j["size"] = m.size;
      j["sha256"] = m.sha256;
      break;
  }
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string encodeWorkerCommand(WorkerCommand command) {
  switch (command) {
    case WorkerCommand::kCancel:
      break;
  }
  return nlohmann::json{{"type", "cancel"}}.dump();
}

std::optional<WorkerCommand> decodeWorkerCommand(std::string_view json_frame) {
  const nlohmann::json j = nlohmann::json::parse(json_frame, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return std::nullopt;
  const auto type = j.find("type");
  if (type == j.end() || !type->is_string()) return std::nullopt;
  if (type->get<std::string>() == "cancel") return WorkerCommand::kCancel;
  return std::nullopt;
}

}  // namespace runout::runoutd
