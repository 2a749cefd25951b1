// The client's CURVE keys (docs/cli.md "Keys"): `runout keygen`, and which keys a connection uses.
// A connection uses CURVE when a server public key is known (--server-key FILE|Z85, env
// RUNOUT_SERVER_KEY, or the file ~/.config/runout/server.pub); it then needs the client's keypair
// (--key PATH, env RUNOUT_KEY, or ~/.config/runout/key.json). With no server key it connects without
// encryption, as a loopback runoutd without --users expects. File format: proto/key_file.h.
#pragma once

#include <optional>
#include <string>

#include "client/options.h"
#include "proto/key_file.h"
#include "shared/base/status.h"

namespace runout::client {

/// Where the keys of a connection come from: the flags (empty when not given) and the environment
/// values (nullptr when unset), passed in for testing.
struct KeySources {
  std::string key_flag;                  ///< --key PATH
  std::string server_key_flag;           ///< --server-key FILE|Z85
  const char* key_env = nullptr;         ///< $RUNOUT_KEY
  const char* server_key_env = nullptr;  ///< $RUNOUT_SERVER_KEY
  std::string default_key_path;          ///< proto::defaultClientKeyPath()
  std::string default_server_pub_path;   ///< proto::defaultServerPubPath()
};

/// The CURVE keys of a connection, or nullopt for a plain one (no server key anywhere, or the first one
/// found is "none": an explicit plain connection). Errors: a server
/// key that is neither a Z85 key nor a readable key file; a server key but no client keypair ("run
/// runout keygen"); a keypair file readable by group or others (proto::readKeyFile refuses it).
Result<std::optional<CurveKeys>> resolveCurveKeys(const KeySources& sources);

/// `runout keygen [--out PATH]`: a new keypair (zmq_curve_keypair) written to PATH (default
/// proto::defaultClientKeyPath()), mode 0600; an existing file is never overwritten.
Result<proto::KeyFile> generateKeyFile(const std::string& path);

}  // namespace runout::client
