#include "server/runoutd/worker_protocol.h"

#include <algorithm>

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
  } else if (t == "progress") {
    m.kind = WorkerMessage::Kind::kProgress;
    m.progress.fraction = std::clamp(number("fraction"), 0.0, 1.0);
    m.progress.time_s = std::max(0.0, number("time_s"));
    m.progress.kinetic_energy_J = std::max(0.0, number("kinetic_energy_J"));
    if (const auto eta = j.find("eta_s"); eta != j.end() && eta->is_number()) {
      m.progress.eta_s = std::max(0.0, eta->get<double>());
    }
  } else if (t == "done") {
    m.kind = WorkerMessage::Kind::kDone;
    const auto status = j.find("status");
    if (status == j.end() || !status->is_string()) return std::nullopt;
    m.status = status->get<std::string>();
    if (const auto msg = j.find("message"); msg != j.end() && msg->is_string())
      m.message = msg->get<std::string>();
    if (const auto s = j.find("summary"); s != j.end() && s->is_object()) m.summary = *s;
  } else {
    return std::nullopt;
  }
  return m;
}

}  // namespace runout::runoutd
