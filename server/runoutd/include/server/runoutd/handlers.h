// The request handlers of runoutd: one decoded request in, one reply out, plus the effects the transport
// must carry out (register a watcher, stop a worker, schedule). No sockets here, so every request type is
// testable alone against a JobStore in a temporary folder. The transport (server.cpp) owns the sockets;
// proto/ owns the serialisation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "proto/messages.h"
#include "server/runoutd/quotas.h"
#include "server/store/job_store.h"

namespace runout::runoutd {

/// What the store does not keep: each job's event sequence number and last progress (lost at a restart;
/// a restarted server starts a job's seq again from a value derived from its record).
///
/// Bounded: a job's entries stay while it is queued or running, and for the newest kTerminalKept jobs
/// seen in a terminal state; older terminal jobs are forgotten and answer as after a restart (seq derived
/// from the record, progress fraction 1 for COMPLETED). Keeping every job's entries was a slow leak (an
/// estimated 400 bytes per finished job, for the server's lifetime: the soak's RSS grew with the jobs it
/// ran).
class JobBook {
 public:
  /// Terminal jobs whose seq and progress are kept exact (about 0.4 MB at most).
  static constexpr std::size_t kTerminalKept = 1024;

  /// The job's current seq (initialised from the record the first time the job is seen).
  std::uint64_t seq(const store::JobRecord& job);
  /// Bumps the job's seq by one (a state change or a progress report) and returns the new value.
  std::uint64_t bump(const store::JobRecord& job);
  /// The job's last progress (zeros when none was reported; fraction 1 once COMPLETED).
  proto::Progress progress(const store::JobRecord& job) const;
  /// Records a progress report.
  void setProgress(const std::string& job_id, const proto::Progress& progress);
  /// Forgets the progress of a job that left RUNNING (its seq is kept).
  void clearProgress(const std::string& job_id);
  /// Marks a RUNNING job as waiting in its backend's queue (a Slurm job not started yet): its status
  /// shows PENDING until its worker reports.
  void setQueued(const std::string& job_id, bool queued);
  /// Whether setQueued(job_id, true) holds.
  bool queued(const std::string& job_id) const { return queued_.count(job_id) != 0; }
  /// Jobs with a seq entry (for the tests of the bound).
  std::size_t size() const { return seq_.size(); }

 private:
  struct SeqEntry {
    std::uint64_t seq = 0;
    bool terminal = false;  ///< listed in terminal_order_
  };
  std::set<std::string> queued_;
  std::map<std::string, SeqEntry> seq_;
  std::map<std::string, proto::Progress> progress_;
  std::deque<std::string> terminal_order_;  ///< terminal jobs, oldest first: evicted beyond kTerminalKept
};

/// The job status record of the protocol for a stored job.
proto::JobStatus toJobStatus(const store::JobRecord& job, JobBook& book);

/// Fixed facts the handlers answer with.
struct HandlerConfig {
  std::string server_version = "runoutd";  ///< hello's server_version
  std::string engine_version;              ///< second cache key of every job
  std::string data_dir;                    ///< results live in data_dir/runs/<id>/
  proto::ServerLimits limits;              ///< what hello announces and the handlers enforce
  QuotaPolicy quotas;                      ///< per-user quotas checked at submit; admins (also for list)
};

/// What the transport must do after sending the reply.
struct Effects {
  std::optional<std::string> watch_job;   ///< register the requester as a watcher of this job
  std::string watch_user;                 ///< the requester of watch_job (watch limits are per user)
  std::vector<std::string> stop_jobs;     ///< RUNNING jobs whose cancel was recorded: stop their workers
  std::vector<store::JobRecord> changed;  ///< jobs whose state this request changed (send state events)
  bool schedule = false;                  ///< new PENDING jobs exist
};

/// A reply and its effects.
struct HandlerOutcome {
  proto::Reply reply;
  Effects effects;
};

/// Turns requests into store calls and replies. Holds references: the store and book outlive it.
class RequestHandler {
 public:
  RequestHandler(store::JobStore& store, JobBook& book, HandlerConfig config);

  /// A raw message (routing-id and delimiter frames already stripped): decodes it and handles it, or
  /// answers the decode error (request_id "" when it could not be read).
  /// `reply_room_bytes` is what the transport may still queue for this client (OutboundLedger): a fetch
  /// chunk that does not fit is answered `unavailable` without reading the file.
  HandlerOutcome handleFrames(const proto::Frames& frames, std::size_t reply_room_bytes = SIZE_MAX);

  /// A decoded request.
  HandlerOutcome handle(const proto::Request& request, std::size_t reply_room_bytes = SIZE_MAX);

  const HandlerConfig& config() const { return config_; }

 private:
  HandlerOutcome hello(const proto::Request& r, const proto::HelloRequest& b);
  HandlerOutcome submit(const proto::Request& r, const proto::SubmitRequest& b);
  HandlerOutcome sweep(const proto::Request& r, const proto::SweepRequest& b);
  HandlerOutcome status(const proto::Request& r, const proto::StatusRequest& b);
  HandlerOutcome list(const proto::Request& r, const proto::ListRequest& b);
  HandlerOutcome watch(const proto::Request& r, const proto::WatchRequest& b);
  HandlerOutcome cancel(const proto::Request& r, const proto::CancelRequest& b);
  HandlerOutcome result(const proto::Request& r, const proto::ResultRequest& b);
  HandlerOutcome fetch(const proto::Request& r, const proto::FetchRequest& b, std::size_t reply_room_bytes);

  /// A job of the requester, or the protocol error (not_found at /job_id for unknown and foreign ids).
  Result<store::JobRecord> ownJob(const std::string& job_id, const std::string& user);

  store::JobStore& store_;
  JobBook& book_;
  HandlerConfig config_;
};

/// The error reply for a store error: the store's "/id" path becomes the request's `path`.
proto::Reply storeErrorReply(const std::string& request_id, Error error, const std::string& path);

}  // namespace runout::runoutd
