// The client's CURVE keys: see client/keys.h.
#include "client/keys.h"

#include <zmq.h>

#include <filesystem>

namespace runout::client {

namespace {

bool given(const char* env) { return env != nullptr && *env != '\0'; }

}  // namespace

Result<std::optional<CurveKeys>> resolveCurveKeys(const KeySources& s) {
  std::string server_key, server_from;
  if (!s.server_key_flag.empty()) {
    server_key = s.server_key_flag;
    server_from = "--server-key";
  } else if (given(s.server_key_env)) {
    server_key = s.server_key_env;
    server_from = "RUNOUT_SERVER_KEY";
  } else if (std::error_code ec; std::filesystem::exists(s.default_server_pub_path, ec)) {
    server_key = s.default_server_pub_path;
    server_from = s.default_server_pub_path;
  } else {
    return std::optional<CurveKeys>();  // no server key: a plain connection
  }
  if (server_key == "none") return std::optional<CurveKeys>();  // asked for a plain connection
  CurveKeys keys;
  if (proto::isZ85Key(server_key)) {
    keys.server_public = server_key;
  } else {
    auto file = proto::readKeyFile(server_key, proto::KeyNeed::kPublicOnly);
    if (!file) {
      Error e = file.error();
      e.message =
          "server key (" + server_from + "): " + e.message + " (give a Z85 key or the server.pub file)";
      return e;
    }
    keys.server_public = file->public_key;
  }
  const std::string key_path = !s.key_flag.empty() ? s.key_flag
                               : given(s.key_env)  ? std::string(s.key_env)
                                                   : s.default_key_path;
  auto mine = proto::readKeyFile(key_path, proto::KeyNeed::kSecret);
  if (!mine) {
    Error e = mine.error();
    if (e.code == ErrorCode::kNotFound) {
      e.message = "the server key is set (" + server_from + ") but there is no client key at " + key_path +
                  ": run `runout keygen` and send its public key to the server's admin (or give --key)";
    }
    return e;
  }
  keys.public_key = mine->public_key;
  keys.secret_key = *mine->secret_key;
  return std::optional<CurveKeys>(keys);
}

Result<proto::KeyFile> generateKeyFile(const std::string& path) {
  char pub[41] = {}, sec[41] = {};
  if (zmq_curve_keypair(pub, sec) != 0) {
    return Error{ErrorCode::kInternal, "zmq_curve_keypair failed: libzmq was built without CURVE", ""};
  }
  proto::KeyFile key{pub, std::string(sec)};
  if (auto w = proto::writeKeyFile(path, key, /*overwrite=*/false); !w) return w.error();
  return key;
}

}  // namespace runout::client
