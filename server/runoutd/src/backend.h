// Where a job attempt runs (docs/server.md "Backends"). runoutd's core (store, protocol, progress
// streaming, cancel, cache, per-user rules) is the same whatever runs the worker; a Backend only starts a
// runout-worker for an attempt, stops it, and tells when it ended. Every worker, whichever backend started
// it, talks to runoutd over the same authenticated worker channel (worker_protocol.h, a per-attempt
// token), so progress, the final report and cancel go one way for all of them.
//
// Why an interface of four calls and not a backend that owns the attempt's life: the life (done message,
// exit, cancel grace, limits, requeue, store failures) is the one part that must behave identically for
// every backend (`runout watch` and `runout result` must not tell them apart), so it stays in one place
// (attempts.cpp) and a backend reports facts ("exited with code 3", "Slurm says NODE_FAIL") only.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/runoutd/options.h"
#include "server/runoutd/remote_protocol.h"
#include "shared/base/status.h"

namespace runout::runoutd {

/// Everything a backend needs to start one attempt's worker.
struct LaunchSpec {
  std::string job_id;
  std::int64_t attempt = 0;
  std::string identity;            ///< workerIdentity(job_id, attempt)
  std::string worker_exe;          ///< runout-worker
  std::string worker_endpoint;     ///< where the worker connects (the worker channel)
  std::string config_path;         ///< the canonical config, written by runoutd
  std::string out_dir;             ///< the attempt's folder (results, worker.log)
  std::string secret;              ///< the attempt's token (worker_auth.h)
  double progress_interval_s = 1;  ///< --progress-interval-s of the worker
  int threads = 1;                 ///< cores for the job (the worker's --max-threads; Slurm's cpus-per-task)
  std::uint64_t memory_limit = 0;  ///< address-space limit [bytes]; 0: none
  double time_limit_s = 0;         ///< the job's estimated wall time [s] (a backend's limit derives from it)
  double max_time_limit_s = 0;     ///< the limit's cap (--max-job-wall-s) [s]; 0: none
  std::string group;               ///< the sweep of a first attempt ("s-00000007"); empty: none (a
                                   ///< single job, or a requeued attempt). Slurm puts a group in one array
};

/// How an attempt ended, as the backend saw it.
struct AttemptEnd {
  std::string identity;  ///< the attempt
  enum class How {
    kExited,  ///< the worker process ended; exit_ok tells exit 0; reason describes any other end
    kLost,    ///< lost through no fault of the job (node failure, preemption, unknown to the backend):
              ///< requeued within --max-attempts
    kFailed,  ///< ended by the backend (time limit, out of memory, cancelled outside runoutd): FAILED
  } how = How::kExited;
  bool exit_ok = false;
  std::string reason;  ///< readable, becomes the job's error
  int signal = 0;      ///< the signal that ended a local worker (0: none or not known)
};

/// One way of running workers. Used from the poll-loop thread only.
class Backend {
 public:
  virtual ~Backend() = default;
  /// "local", "slurm".
  virtual std::string_view name() const = 0;
  /// Attempts running at once, at most (local: --jobs; Slurm: max_jobs of its config).
  virtual int slots() const = 0;
  /// Where and how many jobs run, in words, for runoutd's start-up line ("2 concurrent jobs").
  virtual std::string capacity() const { return std::to_string(slots()) + " concurrent jobs"; }
  /// Starts the worker of one attempt; the backend's handle of it ("pid 4242", "slurm 17") on success.
  virtual Result<std::string> launch(const LaunchSpec& spec) = 0;
  /// Starts several attempts claimed in one scheduling turn; one result per spec, in order. A backend
  /// may submit a group (LaunchSpec::group) as one unit (Slurm: one `sbatch --array`); the default
  /// launches each alone.
  virtual std::vector<Result<std::string>> launchMany(const std::vector<LaunchSpec>& specs) {
    std::vector<Result<std::string>> out;
    out.reserve(specs.size());
    for (const LaunchSpec& s : specs) out.push_back(launch(s));
    return out;
  }
  /// How many submissions (groups) one scheduling turn may start: a backend whose submission is a
  /// command (sbatch, tens to hundreds of ms) starts a few per turn so the loop keeps serving; 0: no bound.
  virtual int submissionsPerTurn() const { return 0; }
  /// A cancel was asked and sent over the worker channel (`connected`: the worker has proved its token
  /// on the channel, so it received it). Local: nothing more (the grace deadline kills); Slurm: scancel
  /// a job that has not connected yet (it may wait in Slurm's queue for hours).
  virtual void cancel(const std::string& identity, bool connected) = 0;
  /// Ends the attempt now (SIGKILL; scancel). Its end is still reported by poll().
  virtual void kill(const std::string& identity) = 0;
  /// Attempts that ended since the last call (non-blocking; a Slurm backend asks squeue at its interval).
  virtual std::vector<AttemptEnd> poll() = 0;
  /// At server shutdown: ends every attempt and waits for the local ones (the store requeues the jobs).
  virtual void shutdown() = 0;

  // The remote backend's part (docs/server.md "Remote workers"): its workers are peers of the worker
  // channel, so it sends there and is told of their messages. The defaults fit a backend that starts its
  // workers itself (local, Slurm).

  /// Sends one JSON frame to a peer of the worker channel; false when it could not go (gone, full).
  using ChannelSend = std::function<bool(const std::string& peer, const std::string& json_frame)>;
  /// Called once, before the first launch.
  virtual void attachChannel(ChannelSend) {}
  /// A worker's session message (remote_protocol.h) from `peer`.
  virtual void onControl(const std::string& /*peer*/, const RemoteControl& /*msg*/) {}
  /// Any message from `peer` arrived (a sign of life).
  virtual void heardFrom(const std::string& /*peer*/) {}
  /// The connection an attempt's messages must come from, where the backend knows it (remote: its
  /// worker's current connection, which changes when the worker reconnects); nullopt: the first
  /// connection that proved the token (local, Slurm).
  virtual std::optional<std::string> channelPeer(const std::string& /*identity*/) const {
    return std::nullopt;
  }
  /// The attempt's done message was taken: its worker is finished with it (remote: its cores are free).
  virtual void finished(const std::string& /*identity*/) {}
  /// True when workers upload their files over the channel (remote) instead of writing the job folder.
  virtual bool uploads() const { return false; }
  /// Bounds of an upload (remote).
  virtual RemoteOptions remoteOptions() const { return {}; }
};

/// The backend named by options.backend ("local", "slurm" or "remote"), configured from
/// options.backend_config.
Result<std::unique_ptr<Backend>> makeBackend(const ServerOptions& options);

}  // namespace runout::runoutd
