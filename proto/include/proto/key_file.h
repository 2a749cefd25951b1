// CURVE key files (PROTOCOL.md section 10): the JSON files that hold a client's or the server's CURVE
// keypair, or only a public key. proto/ owns the format because clients in other languages (the Python
// client) read and write the same files; key generation itself needs libzmq and lives with the callers
// (client/src/keys.cpp, server/runoutd/src/auth/server_keys.cpp).
//
//   keypair:    {"schema": "runout.key/1", "public_key": "<Z85, 40 chars>", "secret_key": "<Z85, 40 chars>"}
//               mode 0600; a file holding a secret key that group or others may read is refused
//   public key: {"schema": "runout.key/1", "public_key": "<Z85, 40 chars>"}, mode 0644
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "shared/base/status.h"

namespace runout::proto {

/// The "schema" value of every key file.
inline constexpr std::string_view kKeySchema = "runout.key/1";

/// A CURVE key in Z85 text (ZeroMQ RFC 32): 40 characters for the 32 key bytes.
inline constexpr std::size_t kZ85KeyChars = 40;

/// The contents of a key file.
struct KeyFile {
  std::string public_key;                 ///< Z85, 40 characters
  std::optional<std::string> secret_key;  ///< Z85, 40 characters; absent in a public-key file
};

/// True when `text` is 40 characters of the Z85 alphabet that decode to 32 bytes (every 5-character
/// group below 2^32).
bool isZ85Key(std::string_view text);

/// Whether a secret key must be in the file.
enum class KeyNeed { kPublicOnly, kSecret };

/// Reads and checks a key file. Errors name the file and the JSON path: not JSON, wrong schema, a key
/// that is not Z85 (`/public_key`), a missing secret key when one is needed (`/secret_key`), and, for a
/// file holding a secret key, a mode that lets group or others read it ("chmod 600 FILE"), or a file
/// that is not a regular file (a symlink is not followed).
Result<KeyFile> readKeyFile(const std::string& path, KeyNeed need);

/// Writes a key file atomically (temporary file beside it, then rename): mode 0600 when it holds a
/// secret key, else 0644. Creates the parent folder (mode 0700) when absent. With `overwrite` false an
/// existing file is an error (kInvalidArgument naming it), so a keypair is never replaced by accident.
Result<bool> writeKeyFile(const std::string& path, const KeyFile& key, bool overwrite);

/// The client's keypair: $XDG_CONFIG_HOME/runout/key.json, else $HOME/.config/runout/key.json.
std::string defaultClientKeyPath();

/// The server's public key as a client keeps it: $XDG_CONFIG_HOME/runout/server.pub, else
/// $HOME/.config/runout/server.pub.
std::string defaultServerPubPath();

}  // namespace runout::proto
