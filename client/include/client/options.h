// What every service command of the runout CLI shares: where the server is, who asks, how long to wait,
// and how to print. Filled by the command line (client/src/main.cpp) and the environment.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace runout::client {

/// The default server endpoint when neither --server nor RUNOUT_SERVER is given.
inline constexpr const char* kDefaultServer = "tcp://127.0.0.1:5555";

/// The CURVE keys of a connection (Z85 text; client/keys.h says where they come from).
struct CurveKeys {
  std::string server_public;  ///< the server's public key
  std::string public_key;     ///< the client's public key
  std::string secret_key;     ///< the client's secret key
};

/// Options common to the service commands.
struct GlobalOptions {
  std::string server = kDefaultServer;  ///< ZeroMQ endpoint of runoutd (--server, env RUNOUT_SERVER)
  std::string user;                     ///< who asks (--user; default $USER or the login name)
  std::int64_t timeout_ms = 5000;       ///< wait for one reply before retrying [ms] (--timeout-ms)
  int retries = 3;                      ///< attempts after the first before giving up (--retries)
  bool json = false;                    ///< one JSON object per line on stdout (--json)
  bool quiet = false;                   ///< ids only, no progress (-q)
  std::string command;                  ///< the subcommand's name, for messages ("status")
  std::optional<CurveKeys> curve;       ///< CURVE keys; nullopt: a plain connection (loopback server)
};

}  // namespace runout::client
