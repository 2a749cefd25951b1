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
  } else if (t == "progress") {
    m.kind = WorkerMessage::Kind::kProgress;
    m.progress.fraction = std::clamp(number("fraction"), 0.0, 1.0);
    m.progress.time_s = std::max(0.0, number("time_s"));
    m.progress.kinetic_energy_J = std::max(0.0, number("kinetic_energy_J"));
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
  } else {
    return std::nullopt;
  }
  return m;
}

}  // namespace runout::runoutd
