// Internal to runoutd: the state of one server, shared by the transport (server.cpp: the poll loop, client
// messages, events, shutdown) and the attempts' life (attempts.cpp: starting attempts through the
// backend, worker messages, their ends, job completion). Which job runs next is the Scheduler's
// (scheduler.h), where it runs the Backend's (backend.h). Not installed; include only from
// server/runoutd/src.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "auth/zap_handler.h"
#include "backend.h"
#include "inbound.h"
#include "outbound.h"
#include "peers.h"
#include "scheduler.h"
#include "server/runoutd/handlers.h"
#include "server/runoutd/options.h"
#include "server/runoutd/upload_receiver.h"
#include "server/runoutd/worker_protocol.h"
#include "server/store/job_store.h"
#include "watchers.h"

namespace runout::runoutd {

using Clock = std::chrono::steady_clock;

/// Blocks SIGTERM, SIGINT and SIGCHLD in the calling thread (and the threads it starts later) and opens
/// the signalfd the poll loop reads them from. Call before the ZeroMQ context starts.
Result<bool> blockServerSignals();

/// Before the store opens: makes DATA_DIR private (mode 700) and refuses a missing or empty database
/// where job folders exist, unless options.init (which moves the folders aside). data_dir.cpp.
Result<bool> prepareDataDir(const ServerOptions& options);

/// Wall clock [unix ms].
inline std::int64_t unixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// The name of this machine, for manifests.
inline std::string hostName() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

/// A frame as a string.
inline std::string sendable(const zmq::message_t& m) {
  return std::string(static_cast<const char*>(m.data()), m.size());
}

/// One job attempt and its worker, whichever backend runs it.
struct Attempt {
  std::string job_id;
  std::string user;
  std::int64_t attempt = 0;
  std::string identity;         ///< workerIdentity(job_id, attempt): the key of this attempt
  std::string secret;           ///< the attempt's token (worker_auth.h), handed over by the backend
  std::string peer;             ///< routing id of the connection that proved the token first
  std::string handle;           ///< the backend's name for it: "pid 4242", "slurm 17"
  std::string out_dir;          ///< its folder: runs/<job> (local) or runs/<job>/attempt-<n> (Slurm)
  std::int64_t started_ms = 0;  ///< [unix ms]
  // What complete() writes into the manifest, taken from the claimed record and the config decoded once
  // at launch: the stored config is not parsed again at the end.
  std::string config_hash;
  std::int64_t created_ms = 0;    ///< [unix ms]
  nlohmann::json seed = nullptr;  ///< the config's seed
  std::int64_t worker_pid = 0;    ///< the worker's pid on its host (ready message; local: spawn)
  std::string worker_host;        ///< the worker's host (ready message); empty: not said yet
  bool connected = false;         ///< a message with the right token came (the worker runs)
  bool finalized = false;         ///< its job reached a terminal state already
  bool cancel_requested = false;
  std::optional<Clock::time_point> kill_at;        ///< kill it then if still alive
  std::optional<Clock::time_point> last_event;     ///< last progress event sent to watchers
  std::optional<Clock::time_point> wall_deadline;  ///< --max-job-wall-s: kill it then
  std::string limit_reason;                        ///< set when a limit killed it: the job's error
  std::uint64_t memory_limit_bytes = 0;            ///< its RLIMIT_AS (0: none)
  /// A remote attempt's files as they arrive (runs/<job>/.upload-<n>/); null for local and Slurm ones.
  std::unique_ptr<UploadReceiver> upload;
};

/// How a send to a client went.
enum class SendResult {
  kSent,
  kFull,  ///< its pipe (ZMQ_SNDHWM) or its reply credit (OutboundLedger) is full: dropped
  kGone,  ///< the peer is not connected (EHOSTUNREACH with ZMQ_ROUTER_MANDATORY)
};

/// Everything one runoutd holds; used from the poll-loop thread only.
class ServerImpl {
 public:
  ServerImpl(ServerOptions options, store::JobStore store, std::unique_ptr<Backend> backend)
      : options_(std::move(options)),
        store_(std::move(store)),
        watchers_(WatcherLimits{options_.max_watchers, options_.max_watchers_per_user,
                                options_.max_watchers_per_job}),
        peers_(options_.max_clients,
               std::chrono::milliseconds(static_cast<std::int64_t>(options_.client_idle_s * 1000))),
        outbound_(options_.max_peer_queued_bytes, options_.max_queued_bytes) {
    backend_ = std::move(backend);
  }

  Result<bool> start();
  int run();
  std::string endpoint_;

 private:
  void onClientMessage(InboundMessage& in);
  void forgetPeer(const std::string& routing_id);
  void expireIdlePeers();
  void onWorkerMessage(std::vector<zmq::message_t>& parts);
  void applyEffects(const Effects& effects);
  void schedule();
  /// Everything of one attempt's start but the backend's part: folders, config, token, limits. The job
  /// is failed (and nullopt returned) when that cannot be done.
  std::optional<std::pair<Attempt, LaunchSpec>> prepareLaunch(const store::JobRecord& job);
  /// A job whose attempt could not be started: FAILED with `reason` (or later, settle.cpp).
  void failLaunch(const std::string& job_id, const std::string& reason);
  void reap();
  void drainWorkerMessages();
  void killOverdue();
  int activeAttempts() const;
  void finishFromDone(Attempt& w, const WorkerMessage& done);
  void onUpload(Attempt& w, const WorkerMessage& msg);
  void finishRemoteDone(Attempt& w, const WorkerMessage& done);
  bool sendToWorker(const std::string& peer, const std::string& json_frame);
  void finishFromEnd(Attempt& w, const AttemptEnd& end);
  void complete(Attempt& w, const nlohmann::json& summary);
  void failJob(Attempt& w, const std::string& reason);
  void requeueJob(Attempt& w, const std::string& reason);
  void cancelJob(Attempt& w);
  void emitState(const store::JobRecord& job);
  void emitEvent(const store::JobRecord& job, proto::EventKind kind);
  SendResult sendToClient(const std::string& routing_id, bool delimiter, const proto::Reply& reply);
  void shutdown();
  // Authentication (server_auth.cpp): the CURVE/ZAP set-up of the client socket before it binds, the
  // user a client message is served as, and the worker-channel check of every worker message.
  Result<bool> setUpClientAuth();
  Result<bool> setUpWorkerAuth();  ///< CURVE on the worker channel when remote.worker_keys are given
  HandlerOutcome handleClient(const zmq::message_t& last_part, const proto::Frames& frames,
                              std::size_t reply_room_bytes);
  bool acceptWorkerPeer(Attempt& w, const std::string& peer, const WorkerMessage& msg);
  void dropWorkerMessage(const std::string& peer, const WorkerMessage& msg, const char* why);
  // Store failures (settle.cpp): a job end the store could not record is retried, then failed.
  void settleLater(const std::string& job_id, std::function<Result<store::JobRecord>()> record,
                   std::string failure, const Error& error);
  void retrySettlements();
  bool diskHasRoom();     ///< false (and logged once) while the data directory has under 8 MiB free
  bool releaseReserve();  ///< deletes DATA_DIR/store.reserve; false when there was none
  void ensureReserve();   ///< (re)creates the 4 MiB reserve when there is room for it
  std::string runDir(const std::string& job_id) const {
    return (std::filesystem::path(options_.data_dir) / "runs" / job_id).string();
  }

  ServerOptions options_;
  store::JobStore store_;
  JobBook book_;
  std::unique_ptr<RequestHandler> handler_;
  zmq::context_t ctx_{1};
  // Before the sockets: destroyed after them, so the CURVE socket never outlives its ZAP handler.
  std::unique_ptr<ZapHandler> zap_;
  zmq::socket_t clients_{ctx_, zmq::socket_type::router};
  zmq::socket_t workers_{ctx_, zmq::socket_type::router};
  std::string worker_endpoint_;
  std::unique_ptr<Backend> backend_;
  std::unique_ptr<Scheduler> scheduler_;
  std::map<std::string, Attempt> attempts_;  ///< by identity; erased when the backend reports the end
  WatcherRegistry watchers_;
  PeerTable peers_;
  OutboundLedger outbound_;
  Clock::time_point next_expiry_ = Clock::now();
  bool schedule_needed_ = true;
  std::uint64_t worker_drops_ = 0;  ///< worker messages dropped (bad token, wrong peer)
  /// Jobs whose end the store could not record yet (disk full): retried by retrySettlements().
  struct Settlement {
    std::string job_id;
    std::string failure;  ///< the reason the job is failed with when it cannot be recorded otherwise
    std::function<Result<store::JobRecord>()> record;  ///< the store call to retry
    int tries = 0;
    Clock::time_point next_try;
  };
  std::vector<Settlement> settlements_;
  Clock::time_point next_periodic_ = Clock::now();
  bool disk_had_room_ = true;
  std::string host_ = hostName();
};

}  // namespace runout::runoutd
