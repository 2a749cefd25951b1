// Pure helpers of the command line; see client/args.h.
#include "client/args.h"

#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <random>

#include "client/exit_codes.h"
#include "client/options.h"
#include "shared/base/hex.h"

namespace runout::client {

namespace {

Error invalid(ErrorCode code, std::string message, std::string path) {
  Error e;
  e.code = code;
  e.message = std::move(message);
  e.path = std::move(path);
  return e;
}

bool isInputError(ErrorCode code) {
  switch (code) {
    case ErrorCode::kParseError:
    case ErrorCode::kWrongType:
    case ErrorCode::kMissingField:
    case ErrorCode::kUnknownField:
    case ErrorCode::kOutOfRange:
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kLimitExceeded:
      return true;
    default:
      return false;
  }
}

bool startsWith(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

}  // namespace

ExitCode exitCodeFor(ErrorCode code, std::string_view path) {
  if (isInputError(code)) {
    const bool in_config =
        startsWith(path, "/config") || startsWith(path, "/base") || startsWith(path, "/grid");
    return in_config ? ExitCode::kInvalidConfig : ExitCode::kUsage;
  }
  switch (code) {
    case ErrorCode::kOk:
      return ExitCode::kOk;
    case ErrorCode::kNotFound:
    case ErrorCode::kForbidden:
      return ExitCode::kNotFound;
    case ErrorCode::kConflict:
    case ErrorCode::kQuotaExceeded:  // like a conflict: not now, for this user; retry once jobs finish
      return ExitCode::kConflict;
    case ErrorCode::kUnavailable:
      return ExitCode::kUnreachable;
    case ErrorCode::kIo:
      return ExitCode::kIo;
    case ErrorCode::kNumerical:
      return ExitCode::kJobFailed;
    case ErrorCode::kCancelled:
      return ExitCode::kCancelled;
    default:
      return ExitCode::kInternal;
  }
}

std::string resolveServer(const std::string& flag, const char* env) {
  if (!flag.empty()) return flag;
  if (env != nullptr && *env != '\0') return env;
  return kDefaultServer;
}

std::string resolveUser(const std::string& flag) {
  if (!flag.empty()) return flag;
  if (const char* u = std::getenv("USER"); u != nullptr && *u != '\0') return u;
  if (const char* l = ::getlogin(); l != nullptr && *l != '\0') return l;
  if (const passwd* pw = ::getpwuid(::getuid()); pw != nullptr && pw->pw_name != nullptr) return pw->pw_name;
  return "unknown";
}

Result<std::pair<std::string, std::vector<nlohmann::json>>> parseAxis(std::string_view text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos) {
    return invalid(ErrorCode::kInvalidArgument,
                   "--axis '" + std::string(text) + "' has no '=': expected NAME=v1,v2,...", "/grid");
  }
  std::string name(text.substr(0, eq));
  if (name.empty())
    return invalid(ErrorCode::kInvalidArgument, "--axis '" + std::string(text) + "' has no name", "/grid");
  std::string_view rest = text.substr(eq + 1);
  std::vector<nlohmann::json> values;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string item(rest.substr(0, comma));
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    if (item.empty()) {
      return invalid(ErrorCode::kInvalidArgument, "--axis " + name + " has an empty value", "/grid/" + name);
    }
    nlohmann::json v = nlohmann::json::parse(item, nullptr, /*allow_exceptions=*/false);
    values.push_back(v.is_discarded() ? nlohmann::json(item) : v);
  }
  if (values.empty()) {
    return invalid(ErrorCode::kInvalidArgument, "--axis " + name + " has no values", "/grid/" + name);
  }
  return std::make_pair(std::move(name), std::move(values));
}

Result<proto::SweepGrid> gridFromJson(const nlohmann::json& grid) {
  if (!grid.is_object())
    return invalid(ErrorCode::kWrongType, "the grid must be a JSON object {key: [values]}", "/grid");
  proto::SweepGrid out;
  for (const auto& [key, values] : grid.items()) {
    if (!values.is_array()) {
      return invalid(ErrorCode::kWrongType, "expected an array of values", "/grid/" + key);
    }
    out[key] = values.get<std::vector<nlohmann::json>>();
  }
  return out;
}

Result<std::vector<proto::JobState>> parseStates(const std::vector<std::string>& names) {
  std::vector<proto::JobState> states;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::string upper = names[i];
    std::transform(upper.begin(), upper.end(), upper.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    std::optional<proto::JobState> s = proto::jobStateFromName(upper);
    if (!s) {
      return invalid(
          ErrorCode::kOutOfRange,
          "unknown state '" + names[i] + "'; allowed PENDING, RUNNING, COMPLETED, FAILED, CANCELLED",
          "/states/" + std::to_string(i));
    }
    states.push_back(*s);
  }
  return states;
}

std::string randomHex(std::size_t digits) {
  std::random_device rd;
  std::string bytes;
  bytes.reserve(digits / 2 + 1);
  while (2 * bytes.size() < digits) bytes.push_back(static_cast<char>(rd() & 0xff));
  std::string out = toHex(bytes);
  out.resize(digits);  // an odd count drops the last byte's low digit
  return out;
}

std::string makeIdempotencyKey(const std::string& user) {
  std::string u;
  for (char c : user.substr(0, 64)) u.push_back((c > ' ' && c < 127) ? c : '_');
  if (u.empty()) u = "user";
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
                      std::chrono::system_clock::now().time_since_epoch())
                      .count();
  return u + "-" + std::to_string(ms) + "-" + randomHex(16);
}

RequestIds::RequestIds() : prefix_(randomHex(8)) {
  // Appended rather than "c" + hex: GCC 12 reports a false -Wrestrict on that operator+ at -O3.
  prefix_.insert(prefix_.begin(), 'c');
}

std::string RequestIds::next() { return prefix_ + "-" + std::to_string(++n_); }

}  // namespace runout::client
