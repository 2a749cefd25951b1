#include "server/runoutd/options.h"

#include <cstdlib>
#include <thread>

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
    "  --max-message-bytes  largest client message, all frames (default 8388608)\n"
    "  --worker-exe         the runout-worker executable (default: next to runoutd)\n"
    "  --progress-interval-s  worker progress report period (default 1)\n"
    "  --cancel-grace-s     SIGKILL a cancelled worker that has not stopped after S seconds (default 1)\n"
    "  --max-attempts       attempts before a job interrupted by a server crash is failed (default 3)\n"
    "  --users              CURVE users file: clients authenticate with keys (docs/server.md); SIGHUP "
    "reloads\n"
    "  --insecure           allow a non-loopback --bind without --users (every request's user is trusted)\n"
    "  --init               start a new store although job folders exist and the database is missing\n";

Error bad(const std::string& message) { return Error{ErrorCode::kInvalidArgument, message, ""}; }

bool parseNumber(const std::string& text, double& out) {
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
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
    } else {
      return bad("unknown option " + flag + " (see --help)");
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
