// CURVE key files: see proto/key_file.h for the format and PROTOCOL.md section 10.
#include "proto/key_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

namespace runout::proto {
namespace {

// The Z85 alphabet of ZeroMQ RFC 32, in digit order.
constexpr std::string_view kZ85Alphabet =
    "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ.-:+=^!/*?&<>()[]{}@%$#";

Error keyError(ErrorCode code, const std::string& path, std::string message, std::string json_path = "") {
  return Error{code, path + ": " + std::move(message), std::move(json_path)};
}

std::string configHome() {
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg != nullptr && *xdg != '\0') return xdg;
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return std::string(home) + "/.config";
  }
  return ".";
}

}  // namespace

bool isZ85Key(std::string_view text) {
  if (text.size() != kZ85KeyChars) return false;
  for (std::size_t group = 0; group < text.size(); group += 5) {
    std::uint64_t value = 0;
    for (std::size_t i = group; i < group + 5; ++i) {
      const auto digit = kZ85Alphabet.find(text[i]);
      if (digit == std::string_view::npos) return false;
      value = value * 85 + digit;
    }
    if (value > 0xffffffffULL) return false;  // five digits reach 85^5 > 2^32: not a 4-byte group
  }
  return true;
}

Result<KeyFile> readKeyFile(const std::string& path, KeyNeed need) {
  // O_NOFOLLOW: a key file planted as a symlink to something else is refused, not read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) {
    const int e = errno;
    return keyError(e == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo, path,
                    e == ELOOP ? "is a symbolic link; give the key file itself" : std::strerror(e));
  }
  struct stat st {};
  std::string text;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size > 65536) {
    ::close(fd);
    return keyError(ErrorCode::kInvalidArgument, path, "is not a regular key file (at most 64 KiB)");
  }
  text.resize(static_cast<std::size_t>(st.st_size));
  const ssize_t got = ::read(fd, text.data(), text.size());
  ::close(fd);
  if (got != static_cast<ssize_t>(text.size())) return keyError(ErrorCode::kIo, path, "short read");

  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return keyError(ErrorCode::kParseError, path, "is not a JSON object");
  const auto schema = j.find("schema");
  if (schema == j.end() || !schema->is_string() || schema->get<std::string>() != kKeySchema) {
    return keyError(ErrorCode::kInvalidArgument, path,
                    "\"schema\" must be \"" + std::string(kKeySchema) + "\"", "/schema");
  }
  KeyFile key;
  const auto pub = j.find("public_key");
  if (pub == j.end() || !pub->is_string() || !isZ85Key(pub->get<std::string>())) {
    return keyError(ErrorCode::kInvalidArgument, path, "\"public_key\" must be a 40-character Z85 key",
                    "/public_key");
  }
  key.public_key = pub->get<std::string>();
  const auto sec = j.find("secret_key");
  if (sec != j.end() && !sec->is_null()) {
    if (!sec->is_string() || !isZ85Key(sec->get<std::string>())) {
      return keyError(ErrorCode::kInvalidArgument, path, "\"secret_key\" must be a 40-character Z85 key",
                      "/secret_key");
    }
    // A secret anyone else on the machine can read is no secret: refuse it (as ssh does).
    if ((st.st_mode & 077) != 0) {
      char mode[8];
      std::snprintf(mode, sizeof mode, "%03o", static_cast<unsigned>(st.st_mode & 0777));
      return keyError(ErrorCode::kForbidden, path,
                      std::string("holds a secret key but has mode ") + mode +
                          " (group or others may read it); run: chmod 600 " + path);
    }
    key.secret_key = sec->get<std::string>();
  }
  if (need == KeyNeed::kSecret && !key.secret_key) {
    return keyError(ErrorCode::kMissingField, path, "has no \"secret_key\" (a public key file?)",
                    "/secret_key");
  }
  return key;
}

Result<bool> writeKeyFile(const std::string& path, const KeyFile& key, bool overwrite) {
  namespace fs = std::filesystem;
  if (!isZ85Key(key.public_key) || (key.secret_key && !isZ85Key(*key.secret_key))) {
    return Error{ErrorCode::kInvalidArgument, "not a Z85 CURVE key", "/public_key"};
  }
  std::error_code ec;
  if (!overwrite && fs::symlink_status(path, ec).type() != fs::file_type::not_found) {
    return Error{ErrorCode::kInvalidArgument, path + " exists already; remove it first to make a new key",
                 ""};
  }
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::exists(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) return Error{ErrorCode::kIo, "cannot create " + parent.string() + ": " + ec.message(), ""};
    ::chmod(parent.c_str(), 0700);
  }
  nlohmann::json j = {{"schema", kKeySchema}, {"public_key", key.public_key}};
  if (key.secret_key) j["secret_key"] = *key.secret_key;
  const std::string text = j.dump(2) + "\n";
  const mode_t mode = key.secret_key ? 0600 : 0644;
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) return Error{ErrorCode::kIo, "cannot create " + tmp + ": " + std::strerror(errno), ""};
  // fchmod, not the open mode: the umask must not widen or narrow what the format asks for.
  const bool written = ::fchmod(fd, mode) == 0 &&
                       ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
                       ::fsync(fd) == 0;
  const int e = errno;
  ::close(fd);
  if (!written) {
    ::unlink(tmp.c_str());
    return Error{ErrorCode::kIo, "cannot write " + tmp + ": " + std::strerror(e), ""};
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int re = errno;
    ::unlink(tmp.c_str());
    return Error{ErrorCode::kIo, "cannot rename " + tmp + " to " + path + ": " + std::strerror(re), ""};
  }
  return true;
}

std::string defaultClientKeyPath() { return configHome() + "/runout/key.json"; }

std::string defaultServerPubPath() { return configHome() + "/runout/server.pub"; }

}  // namespace runout::proto
