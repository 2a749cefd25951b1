// Command-line options of runoutd, parsed into plain data (no sockets, no files touched here).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "shared/base/status.h"

namespace runout::runoutd {

/// How runoutd was asked to run (docs/server.md lists the flags).
struct ServerOptions {
  std::string bind = "tcp://127.0.0.1:5555";  ///< client ROUTER endpoint; port 0 picks a free port
  std::string endpoint_file;                  ///< when set: the bound endpoint is written here (atomically)
  std::string data_dir;                       ///< job store and runs/; empty: defaultDataDir()
  int jobs = 0;  ///< concurrent jobs (worker processes); < 0: core count; 0: queue only
  std::size_t max_message_bytes = std::size_t{8} << 20;  ///< largest client message, all frames [bytes]
  std::string worker_exe;                                ///< runout-worker; empty: next to runoutd
  double progress_interval_s = 1.0;                      ///< how often a worker reports progress [s]
  double cancel_grace_s = 1.0;                           ///< SIGKILL a cancelled worker after this long [s]
  int max_attempts = 3;    ///< attempts before an interrupted job FAILS instead of rerunning
  std::string users_file;  ///< CURVE users file (docs/server.md "Authentication"); empty: no authentication
  bool insecure = false;   ///< allow a non-loopback --bind without --users (trusting every request's user)
  bool init = false;       ///< start a new store where job folders exist but the database is missing
};

/// True when `endpoint` can be reached from this machine only: tcp:// on 127.0.0.0/8, [::1] or
/// localhost, and ipc:// and inproc://. Anything else (0.0.0.0, *, a host name, an interface) is not.
bool isLocalOnlyEndpoint(const std::string& endpoint);

/// $XDG_DATA_HOME/runout, else $HOME/.local/share/runout, else ./runout-data.
std::string defaultDataDir();

/// Parses argv (argv[0] is the program). Errors are kInvalidArgument with the flag in the message;
/// `--help` sets help_text and returns the defaults.
struct ParsedOptions {
  ServerOptions options;
  std::string help_text;  ///< non-empty when --help was given: print it and exit 0
};
Result<ParsedOptions> parseOptions(const std::vector<std::string>& args);

}  // namespace runout::runoutd
