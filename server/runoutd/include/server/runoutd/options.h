// Command-line options of runoutd, parsed into plain data (no sockets, no files touched here).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "shared/base/status.h"

namespace runout::runoutd {

/// How runoutd was asked to run (docs/server.md lists the flags).
/// The Slurm backend's settings (docs/server.md "Backends"; the "slurm" object of the --config file).
struct SlurmOptions {
  std::string partition;                ///< sbatch --partition; empty: the cluster's default
  std::string account;                  ///< sbatch --account; empty: the user's default
  std::string qos;                      ///< sbatch --qos; empty: the default
  std::vector<std::string> extra_args;  ///< more sbatch arguments, each one word ("--mem=4G")
  std::string sbatch = "sbatch";        ///< the commands (a PATH name or a full path)
  std::string squeue = "squeue";
  std::string scontrol = "scontrol";
  std::string scancel = "scancel";
  std::string sacct = "sacct";
  bool use_sacct = false;          ///< ask sacct for jobs scontrol no longer knows (accounting configured)
  double poll_interval_s = 5;      ///< how often squeue is asked about our jobs [s], [0.2, 600]
  int max_jobs = 100;              ///< attempts submitted to Slurm at once, [1, 100000]
  double time_limit_factor = 4;    ///< --time = this x the job's estimated wall time, [1, 1000]
  double min_time_limit_min = 10;  ///< ... at least this many minutes, [1, 525600]
  double grain_step_s = 2e-6;      ///< the estimate's cost of one grain for one step on one core [s]
  bool arrays = true;              ///< a sweep's first attempts go to Slurm as one `sbatch --array`
  int array_throttle = 0;          ///< the array's "%K": at most K of its tasks run at once; 0: no limit
};

/// The remote backend's settings (docs/server.md "Remote workers"; the "remote" object of the --config file).
struct RemoteOptions {
  std::string listen;               ///< the worker channel's endpoint for remote workers; empty: worker_bind
  double heartbeat_timeout_s = 30;  ///< a worker silent this long is lost, its jobs requeued [s], [1, 3600]
  std::vector<std::string>
      worker_keys;  ///< Z85 CURVE public keys of the workers allowed to join; empty: none
                    ///< needed (then listen must be this machine only, or --insecure)
  std::uint64_t max_chunk_bytes = std::uint64_t{1} << 20;       ///< one upload chunk [bytes]
  std::uint64_t max_files = 64;                                 ///< files one job may upload
  std::uint64_t max_job_output_bytes = std::uint64_t{4} << 30;  ///< all files of one job [bytes]
};

struct ServerOptions {
  std::string bind = "tcp://127.0.0.1:5555";  ///< client ROUTER endpoint; port 0 picks a free port
  std::string endpoint_file;                  ///< when set: the bound endpoint is written here (atomically)
  std::string data_dir;                       ///< job store and runs/; empty: defaultDataDir()
  int jobs = 0;  ///< concurrent jobs (worker processes); < 0: core count; 0: queue only
  std::size_t max_message_bytes = std::size_t{2} << 20;  ///< largest client message, all frames [bytes]
  std::string worker_exe;                                ///< runout-worker; empty: next to runoutd
  double progress_interval_s = 1.0;                      ///< how often a worker reports progress [s]
  double cancel_grace_s = 1.0;                           ///< SIGKILL a cancelled worker after this long [s]
  int max_attempts = 3;    ///< attempts before an interrupted job FAILS instead of rerunning
  std::string users_file;  ///< CURVE users file (docs/server.md "Authentication"); empty: no authentication
  bool insecure = false;   ///< allow a non-loopback --bind without --users (trusting every request's user)
  bool init = false;       ///< start a new store where job folders exist but the database is missing

  // Bounds on what clients can make the server hold (docs/server.md, "Limits"). 0 means no limit where
  // a comment says so.
  std::size_t max_clients = 1000;    ///< client peers (routing ids) served at once; more get `unavailable`
  double client_idle_s = 600;        ///< a peer silent this long is forgotten (its watches end) [s]
  std::size_t max_watchers = 10000;  ///< watches held in total
  std::size_t max_watchers_per_user = 1000;                   ///< watches one user holds
  std::size_t max_watchers_per_job = 100;                     ///< watches of one job
  std::size_t max_peer_queued_bytes = std::size_t{16} << 20;  ///< replies queued for one peer [bytes]
  std::size_t max_queued_bytes = std::size_t{128} << 20;      ///< replies queued for all peers [bytes]
  int client_sndhwm = 1000;  ///< ZMQ_SNDHWM of the client socket [messages per peer]
  std::uint64_t max_job_memory_bytes = std::uint64_t{8} << 30;  ///< RLIMIT_AS cap of a worker; 0: none
  double max_job_wall_s = 86400;  ///< a worker running longer is killed; 0: none

  // Quotas and fair share (docs/server.md, "Quotas and fair share"); admins are exempt.
  std::int64_t quota_queued_jobs = 1000;  ///< PENDING jobs per user; 0: no limit
  int quota_running_jobs = 0;             ///< RUNNING jobs per user; 0: only --jobs limits
  double quota_core_hours = 0;            ///< core-hours per user (all time); 0: no limit
  int cores_per_job = 1;                  ///< cores one job counts for in core-hours
  std::vector<std::string> admins;        ///< users exempt from quotas (besides the users file's admins)

  // Backends (docs/server.md "Backends").
  std::string backend = "local";                  ///< "local" (worker processes here), "slurm" or "remote"
  std::string config_file;                        ///< --config: JSON with "backend", "worker_bind", "slurm"
  std::string worker_bind = "tcp://127.0.0.1:0";  ///< the worker channel's ROUTER endpoint
  std::string worker_endpoint;                    ///< what workers connect to; empty: the bound worker_bind
  SlurmOptions slurm;                             ///< the "slurm" object of the config file
  RemoteOptions remote;                           ///< the "remote" object of the config file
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
