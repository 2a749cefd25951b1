#include "server/runoutd/options.h"

#include <cstdlib>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "proto/key_file.h"

namespace runout::runoutd {

namespace {

constexpr const char* kHelp =
    "usage: runoutd [--bind ENDPOINT] [--endpoint-file FILE] [--data-dir DIR] [--jobs N]\n"
    "               [--max-message-bytes N] [--worker-exe PATH] [--progress-interval-s S]\n"
    "               [--cancel-grace-s S] [--max-attempts N] [--users FILE] [--insecure] [--init]\n"
    "  --bind               client ROUTER endpoint (default tcp://127.0.0.1:5555; port 0: any free port)\n"
    "  --endpoint-file      write the bound endpoint to FILE (atomically) once bound\n"
    "  --data-dir           job store and runs/<id>/ (default $XDG_DATA_HOME/runout or "
    "~/.local/share/runout)\n"
    "  --jobs               concurrent jobs, one worker process each (default: core count; 0: queue only)\n"
    "  --max-message-bytes  largest client message, all frames (default 2097152)\n"
    "  --worker-exe         the runout-worker executable (default: next to runoutd)\n"
    "  --progress-interval-s  worker progress report period (default 1)\n"
    "  --cancel-grace-s     SIGKILL a cancelled worker that has not stopped after S seconds (default 1)\n"
    "  --max-attempts       attempts before a job interrupted by a server crash is failed (default 3)\n"
    "  --users              CURVE users file: clients authenticate with keys (docs/server.md); SIGHUP "
    "reloads\n"
    "  --insecure           allow a non-loopback --bind without --users (every request's user is trusted)\n"
    "  --init               start a new store although job folders exist and the database is missing\n"
    "backends (docs/server.md, \"Backends\"):\n"
    "  --backend NAME       where workers run: local (default: processes here), slurm (sbatch) or\n"
    "                       remote (runout-worker --connect on other hosts)\n"
    "  --config FILE        JSON: \"backend\", \"worker_bind\", \"worker_endpoint\", \"slurm\": {...},\n"
    "                       \"remote\": {...}\n"
    "  --worker-bind E      the worker channel's endpoint (default tcp://127.0.0.1:0)\n"
    "  --worker-endpoint E  what workers connect to (default: the bound --worker-bind)\n"

    "limits (docs/server.md, \"Limits\"; 0 = no limit where marked *):\n"
    "  --max-clients N            client connections (routing ids) served at once (default 1000)\n"
    "  --client-idle-s S          forget a client silent for S seconds that holds no watch (default 600)\n"
    "  --max-watchers N           watches in total (default 10000)\n"
    "  --max-watchers-per-user N  (default 1000)\n"
    "  --max-watchers-per-job N   (default 100)\n"
    "  --max-peer-queued-bytes N  reply bytes queued for one client (default 16777216)\n"
    "  --max-queued-bytes N       reply bytes queued for all clients (default 134217728)\n"
    "  --client-sndhwm N          ZMQ_SNDHWM of the client socket, messages per client (default 1000)\n"
    "  --max-job-memory-bytes N   * address-space limit of a worker (default 8589934592)\n"
    "  --max-job-wall-s S         * wall-time limit of a worker (default 86400)\n"
    "quotas per user (admins exempt):\n"
    "  --quota-queued-jobs N      * PENDING jobs (default 1000)\n"
    "  --quota-running-jobs N     * RUNNING jobs (default 0: only --jobs limits)\n"
    "  --quota-core-hours H       * core-hours used, all time (default 0)\n"
    "  --cores-per-job N          cores a job counts for in core-hours (default 1)\n"
    "  --admin USER               exempt USER from quotas (repeatable; the users file's admins are\n"
    "                             exempt too)\n";

Error bad(const std::string& message) { return Error{ErrorCode::kInvalidArgument, message, ""}; }

bool parseNumber(const std::string& text, double& out) {
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
}

/// The limit and quota flags: nullopt when `flag` is not one of them, else true or the error.
std::optional<Result<bool>> parseLimitOption(const std::string& flag, const std::string& value, bool numeric,
                                             double number, ServerOptions& o) {
  struct Rule {
    const char* flag;
    double lo, hi;
    bool integer;
    std::function<void(double)> set;
  };
  const Rule rules[] = {
      {"--max-clients", 1, 1e6, true, [&](double v) { o.max_clients = static_cast<std::size_t>(v); }},
      {"--client-idle-s", 1, 1e7, false, [&](double v) { o.client_idle_s = v; }},
      {"--max-watchers", 1, 1e7, true, [&](double v) { o.max_watchers = static_cast<std::size_t>(v); }},
      {"--max-watchers-per-user", 1, 1e7, true,
       [&](double v) { o.max_watchers_per_user = static_cast<std::size_t>(v); }},
      {"--max-watchers-per-job", 1, 1e7, true,
       [&](double v) { o.max_watchers_per_job = static_cast<std::size_t>(v); }},
      {"--max-peer-queued-bytes", double(std::size_t{1} << 20), double(std::size_t{1} << 36), true,
       [&](double v) { o.max_peer_queued_bytes = static_cast<std::size_t>(v); }},
      {"--max-queued-bytes", double(std::size_t{1} << 20), double(std::size_t{1} << 40), true,
       [&](double v) { o.max_queued_bytes = static_cast<std::size_t>(v); }},
      {"--client-sndhwm", 10, 1e6, true, [&](double v) { o.client_sndhwm = static_cast<int>(v); }},
      {"--max-job-memory-bytes", 0, 1e15, true,
       [&](double v) { o.max_job_memory_bytes = static_cast<std::uint64_t>(v); }},
      {"--max-job-wall-s", 0, 1e8, false, [&](double v) { o.max_job_wall_s = v; }},
      {"--quota-queued-jobs", 0, 1e9, true,
       [&](double v) { o.quota_queued_jobs = static_cast<std::int64_t>(v); }},
      {"--quota-running-jobs", 0, 1e6, true, [&](double v) { o.quota_running_jobs = static_cast<int>(v); }},
      {"--quota-core-hours", 0, 1e9, false, [&](double v) { o.quota_core_hours = v; }},
      {"--cores-per-job", 1, 1024, true, [&](double v) { o.cores_per_job = static_cast<int>(v); }},
  };
  for (const Rule& r : rules) {
    if (flag != r.flag) continue;
    const bool whole = !r.integer || number == static_cast<double>(static_cast<std::int64_t>(number));
    if (!numeric || !(number >= r.lo && number <= r.hi) || !whole) {
      std::ostringstream msg;
      msg << flag << " must be " << (r.integer ? "an integer " : "") << "in [" << r.lo << ", " << r.hi
          << "], not " << value;
      return Result<bool>(bad(msg.str()));
    }
    r.set(number);
    return Result<bool>(true);
  }
  return std::nullopt;
}

// The "remote" object of the --config file (docs/server.md "Remote workers").
Result<bool> loadRemoteSection(const nlohmann::json& remote, RemoteOptions& ro,
                               const std::function<std::string(const std::string&)>& where) {
  if (!remote.is_object()) return bad(where("/remote") + " must be an object");
  for (const auto& [key, value] : remote.items()) {
    const std::string at = "/remote/" + key;
    auto number = [&](double lo, double hi, bool integer) -> std::optional<double> {
      if (!value.is_number() || value.get<double>() < lo || value.get<double>() > hi ||
          (integer && !value.is_number_integer())) {
        return std::nullopt;
      }
      return value.get<double>();
    };
    auto range = [&](double lo, double hi, bool integer) {
      std::ostringstream msg;
      msg << where(at) << " must be " << (integer ? "an integer " : "a number ") << "in [" << lo << ", " << hi
          << "]";
      return bad(msg.str());
    };
    if (key == "listen") {
      if (!value.is_string()) return bad(where(at) + " must be a string (an endpoint, tcp://HOST:PORT)");
      ro.listen = value.get<std::string>();
    } else if (key == "heartbeat_timeout_s") {
      const auto v = number(1, 3600, false);
      if (!v) return range(1, 3600, false);
      ro.heartbeat_timeout_s = *v;
    } else if (key == "max_chunk_bytes") {
      const auto v = number(4096, 64 << 20, true);
      if (!v) return range(4096, 64 << 20, true);
      ro.max_chunk_bytes = static_cast<std::uint64_t>(*v);
    } else if (key == "max_files") {
      const auto v = number(1, 10000, true);
      if (!v) return range(1, 10000, true);
      ro.max_files = static_cast<std::uint64_t>(*v);
    } else if (key == "max_job_output_bytes") {
      const auto v = number(1 << 20, 1e15, true);
      if (!v) return range(1 << 20, 1e15, true);
      ro.max_job_output_bytes = static_cast<std::uint64_t>(*v);
    } else if (key == "worker_keys") {
      if (!value.is_array()) return bad(where(at) + " must be an array of Z85 public keys (40 characters)");
      ro.worker_keys.clear();
      for (std::size_t i = 0; i < value.size(); ++i) {
        if (!value[i].is_string() || !proto::isZ85Key(value[i].get<std::string>())) {
          return bad(where(at + "/" + std::to_string(i)) +
                     " must be a Z85 public key of 40 characters (runout keygen prints one)");
        }
        ro.worker_keys.push_back(value[i].get<std::string>());
      }
    } else {
      return bad(where(at) +
                 " is not a known key (listen, heartbeat_timeout_s, worker_keys, max_chunk_bytes, max_files, "
                 "max_job_output_bytes)");
    }
  }
  return true;
}

// Reads the --config file into `o`: {"backend", "worker_bind", "worker_endpoint", "slurm": {...}}. An
// unknown key is an error naming it (a typo must not silently fall back to a default), as is a value of
// the wrong type or out of its range. `backend_given`: --backend on the command line wins over the file.
Result<bool> loadConfigFile(const std::string& path, ServerOptions& o, bool backend_given) {
  std::ifstream in(path);
  if (!in) return bad("--config " + path + ": cannot read the file");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object()) return bad("--config " + path + ": not a JSON object");
  auto where = [&](const std::string& p) { return "--config " + path + ": " + p; };
  auto text = [&](const nlohmann::json& obj, const char* key, std::string& out, const std::string& at) {
    const auto it = obj.find(key);
    if (it == obj.end()) return Result<bool>(true);
    if (!it->is_string()) return Result<bool>(bad(where(at + "/" + key) + " must be a string"));
    out = it->get<std::string>();
    return Result<bool>(true);
  };
  for (const auto& [key, value] : j.items()) {
    if (key != "backend" && key != "worker_bind" && key != "worker_endpoint" && key != "slurm" &&
        key != "remote") {
      return bad(where("/" + key) +
                 " is not a known key (backend, worker_bind, worker_endpoint, slurm, remote)");
    }
  }
  std::string backend = o.backend;
  if (auto r = text(j, "backend", backend, ""); !r) return r;
  if (!backend_given) o.backend = backend;
  if (auto r = text(j, "worker_bind", o.worker_bind, ""); !r) return r;
  if (auto r = text(j, "worker_endpoint", o.worker_endpoint, ""); !r) return r;
  if (const auto remote = j.find("remote"); remote != j.end()) {
    if (auto r = loadRemoteSection(*remote, o.remote, where); !r) return r;
  }
  const auto slurm = j.find("slurm");
  if (slurm == j.end()) return true;
  if (!slurm->is_object()) return bad(where("/slurm") + " must be an object");
  SlurmOptions& so = o.slurm;
  struct Num {
    const char* key;
    double lo, hi;
    bool integer;
    std::function<void(double)> set;
  };
  const Num nums[] = {
      {"poll_interval_s", 0.2, 600, false, [&](double v) { so.poll_interval_s = v; }},
      {"max_jobs", 1, 100000, true, [&](double v) { so.max_jobs = static_cast<int>(v); }},
      {"time_limit_factor", 1, 1000, false, [&](double v) { so.time_limit_factor = v; }},
      {"min_time_limit_min", 1, 525600, false, [&](double v) { so.min_time_limit_min = v; }},
      {"grain_step_s", 1e-12, 1, false, [&](double v) { so.grain_step_s = v; }},
      {"array_throttle", 0, 100000, true, [&](double v) { so.array_throttle = static_cast<int>(v); }},
  };
  std::pair<const char*, std::string*> texts[] = {
      {"partition", &so.partition}, {"account", &so.account}, {"qos", &so.qos},
      {"sbatch", &so.sbatch},       {"squeue", &so.squeue},   {"scontrol", &so.scontrol},
      {"scancel", &so.scancel},     {"sacct", &so.sacct},
  };
  for (const auto& [key, value] : slurm->items()) {
    const std::string at = "/slurm/" + key;
    bool known = false;
    for (const Num& n : nums) {
      if (key != n.key) continue;
      known = true;
      const bool ok = value.is_number() && value.get<double>() >= n.lo && value.get<double>() <= n.hi &&
                      (!n.integer || value.is_number_integer());
      if (!ok) {
        std::ostringstream msg;
        msg << where(at) << " must be " << (n.integer ? "an integer " : "a number ") << "in [" << n.lo << ", "
            << n.hi << "]";
        return bad(msg.str());
      }
      n.set(value.get<double>());
    }
    for (auto& [name, out] : texts) {
      if (key != name) continue;
      known = true;
      if (!value.is_string()) return bad(where(at) + " must be a string");
      *out = value.get<std::string>();
    }
    if (key == "use_sacct" || key == "arrays") {
      known = true;
      if (!value.is_boolean()) return bad(where(at) + " must be true or false");
      (key == "arrays" ? so.arrays : so.use_sacct) = value.get<bool>();
    }
    if (key == "extra_args") {
      known = true;
      if (!value.is_array()) return bad(where(at) + " must be an array of strings");
      so.extra_args.clear();
      for (const auto& a : value) {
        if (!a.is_string()) return bad(where(at) + " must be an array of strings");
        so.extra_args.push_back(a.get<std::string>());
      }
    }
    if (!known) {
      return bad(
          where(at) +
          " is not a known key (partition, account, qos, extra_args, sbatch, squeue, scontrol, scancel, "
          "sacct, use_sacct, poll_interval_s, max_jobs, time_limit_factor, min_time_limit_min, "
          "grain_step_s, arrays, array_throttle)");
    }
  }
  return true;
}

}  // namespace

std::string defaultDataDir() {
  if (const char* xdg = std::getenv("XDG_DATA_HOME"); xdg != nullptr && *xdg != '\0') {
    return std::string(xdg) + "/runout";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return std::string(home) + "/.local/share/runout";
  }
  return "runout-data";
}

Result<ParsedOptions> parseOptions(const std::vector<std::string>& args) {
  ParsedOptions parsed;
  ServerOptions& o = parsed.options;
  o.jobs = static_cast<int>(std::thread::hardware_concurrency());
  if (o.jobs <= 0) o.jobs = 1;
  bool backend_given = false;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& flag = args[i];
    if (flag == "--help" || flag == "-h") {
      parsed.help_text = kHelp;
      return parsed;
    }
    if (flag == "--insecure" || flag == "--init") {
      (flag == "--insecure" ? o.insecure : o.init) = true;
      continue;
    }
    if (i + 1 >= args.size()) return bad(flag + " needs a value (see --help)");
    const std::string& value = args[++i];
    double number = 0.0;
    const bool numeric = parseNumber(value, number);
    if (flag == "--bind") {
      o.bind = value;
    } else if (flag == "--endpoint-file") {
      o.endpoint_file = value;
    } else if (flag == "--data-dir") {
      o.data_dir = value;
    } else if (flag == "--users") {
      o.users_file = value;
    } else if (flag == "--worker-exe") {
      o.worker_exe = value;
    } else if (flag == "--jobs") {
      if (!numeric || number < 0 || number > 1024 || number != static_cast<int>(number)) {
        return bad("--jobs must be an integer in [0, 1024], not " + value);
      }
      o.jobs = static_cast<int>(number);
    } else if (flag == "--max-message-bytes") {
      if (!numeric || number < 1024 || number > double(std::size_t{1} << 30)) {
        return bad("--max-message-bytes must be in [1024, 2^30], not " + value);
      }
      o.max_message_bytes = static_cast<std::size_t>(number);
    } else if (flag == "--progress-interval-s") {
      if (!numeric || !(number >= 0.05 && number <= 60))
        return bad("--progress-interval-s must be in [0.05, 60]");
      o.progress_interval_s = number;
    } else if (flag == "--cancel-grace-s") {
      if (!numeric || !(number >= 0 && number <= 60)) return bad("--cancel-grace-s must be in [0, 60]");
      o.cancel_grace_s = number;
    } else if (flag == "--max-attempts") {
      if (!numeric || number < 1 || number > 100 || number != static_cast<int>(number)) {
        return bad("--max-attempts must be an integer in [1, 100]");
      }
      o.max_attempts = static_cast<int>(number);
    } else if (flag == "--admin") {
      o.admins.push_back(value);
    } else if (flag == "--backend") {
      o.backend = value;
      backend_given = true;
    } else if (flag == "--config") {
      o.config_file = value;
    } else if (flag == "--worker-bind") {
      o.worker_bind = value;
    } else if (flag == "--worker-endpoint") {
      o.worker_endpoint = value;
    } else if (auto limited = parseLimitOption(flag, value, numeric, number, o)) {
      if (!*limited) return limited->error();
    } else {
      return bad("unknown option " + flag + " (see --help)");
    }
  }
  if (!o.config_file.empty()) {
    if (auto loaded = loadConfigFile(o.config_file, o, backend_given); !loaded) return loaded.error();
  }
  if (o.backend != "local" && o.backend != "slurm" && o.backend != "remote") {
    return bad("--backend must be local, slurm or remote, not " + o.backend);
  }
  if (o.backend == "remote") {
    // The remote workers' endpoint is the worker channel's.
    if (!o.remote.listen.empty()) o.worker_bind = o.remote.listen;
    if (o.remote.worker_keys.empty() && !o.insecure && !isLocalOnlyEndpoint(o.worker_bind)) {
      return bad("remote.listen " + o.worker_bind +
                 " is reachable from other machines, and without remote.worker_keys any process there could "
                 "take jobs and their tokens: list the workers' CURVE public keys (docs/server.md \"Remote "
                 "workers\") or, on a network you trust, give --insecure");
    }
  }
  if (o.data_dir.empty()) o.data_dir = defaultDataDir();
  if (o.users_file.empty() && !o.insecure && !isLocalOnlyEndpoint(o.bind)) {
    return bad("--bind " + o.bind +
               " is reachable from other machines, and without --users every request's user is trusted: "
               "give --users FILE (CURVE keys, docs/server.md) or, on a network you trust, --insecure");
  }
  return parsed;
}

bool isLocalOnlyEndpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  const std::string rest = endpoint.substr(6);
  // The host part ends at the last ':' (the port); "[::1]:5555" keeps its brackets.
  const auto colon = rest.rfind(':');
  const std::string host = colon == std::string::npos ? rest : rest.substr(0, colon);
  if (host == "localhost" || host == "[::1]") return true;
  // 127.0.0.0/8, written as a dotted quad of digits.
  if (host.rfind("127.", 0) != 0) return false;
  int dots = 0;
  for (char c : host) {
    if (c == '.') {
      ++dots;
    } else if (c < '0' || c > '9') {
      return false;
    }
  }
  return dots == 3;
}

}  // namespace runout::runoutd
