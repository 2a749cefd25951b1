// The durable job store of runoutd: one SQLite database (WAL, synchronous=FULL) in the server's data
// directory. Every operation that changes a job is one committed `BEGIN IMMEDIATE ... COMMIT`
// transaction: when a mutating call returns ok, the change is on disk and survives a crash of the
// process or the machine, so the server may reply only after the call returns. Schema, transactions,
// recovery policy and id format are documented in docs/job-store.md.
//
// Concurrency model: a JobStore owns one sqlite3 connection and must be used from one thread at a time
// (the server's store thread); it is movable, not copyable, and has no internal locking. open() also
// takes an exclusive advisory lock (flock) on DATA_DIR/store.lock, so a second store on the same data
// directory, in this process or another, is refused: recoverAfterRestart() would otherwise requeue jobs
// that a live server is still running. Read-only tools (`sqlite3 -readonly`) can read concurrently.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "proto/job_state.h"
#include "shared/base/status.h"

struct sqlite3;

namespace runout::store {

// The job's state is proto::JobState (proto/job_state.h): one enum and one transition table for the wire,
// the store and the scheduler. Stored as its upper-case name (the schema's CHECK constraint).
using proto::isTerminal;
using proto::isValidTransition;
using proto::JobState;
using proto::jobStateFromName;
using proto::jobStateName;
using proto::kJobStateCount;

/// FNV-1a 64-bit hash of bytes (offset basis 0xcbf29ce484222325, prime 0x100000001b3), as 16 lower-case
/// hex digits. Fowler, Noll, Vo, "FNV hash", IETF draft-eastlake-fnv.
std::string fnv1a64Hex(std::string_view bytes);

/// The store's config hash: fnv1a64Hex of the canonical config JSON (seed included; the engine version
/// is a separate column, not part of the hash). It only indexes the cache: a cache hit also requires the
/// stored canonical config to be byte-identical, so a (possibly crafted) FNV collision never serves the
/// result of a different config.
std::string configHash(std::string_view canonical_config_json);

/// One job as stored. Ids are "j-" + the job counter zero-padded to 8 digits ("j-00000042"): the
/// counter never goes back, so ids are never reused. Times are unix epoch milliseconds.
struct JobRecord {
  std::string id;                                   ///< "j-00000042"
  std::string user;                                 ///< owner (the submitting user)
  JobState state = JobState::kPending;              ///< current state
  std::string config_json;                          ///< canonical config (immutable)
  std::string config_hash;                          ///< cache key over config_json (configHash by default)
  std::string engine_version;                       ///< engine build that must run it (second cache key)
  std::optional<std::string> sweep_id;              ///< "s-00000007" when part of a sweep
  std::optional<std::string> idempotency_key;       ///< the submit's key, unique per user
  std::int64_t created_ms = 0;                      ///< submit time [unix ms]
  std::optional<std::int64_t> started_ms;           ///< start of the latest attempt [unix ms]
  std::optional<std::int64_t> finished_ms;          ///< entry into a terminal state [unix ms]
  int attempts = 0;                                 ///< times claimed (incremented by claimNext only)
  std::optional<std::string> worker;                ///< worker of the running attempt
  std::optional<std::string> error;                 ///< reason of a FAILED job
  std::optional<std::string> result_dir;            ///< folder of the outputs of a COMPLETED job
  std::optional<std::string> summary_json;          ///< summary of a COMPLETED job
  std::optional<std::string> cached_from;           ///< id of the job that actually ran, for a cache hit
  std::optional<std::int64_t> cancel_requested_ms;  ///< when a cancel of the RUNNING job was asked [unix ms]
};

/// One sweep: many jobs created by one request. Ids are "s-" + an 8-digit counter.
struct SweepRecord {
  std::string id;                              ///< "s-00000007"
  std::string user;                            ///< owner
  std::int64_t created_ms = 0;                 ///< [unix ms]
  std::string base_json;                       ///< base config the grid was applied to
  std::string grid_json;                       ///< parameter grid
  int n_jobs = 0;                              ///< number of jobs created with it
  std::optional<std::string> idempotency_key;  ///< the sweep request's key, unique per user
};

/// What to submit: one config for one user.
struct JobSubmission {
  std::string user;                            ///< owner; must not be empty
  std::string config_json;                     ///< canonical config; must not be empty
  std::string config_hash;                     ///< empty: the store computes configHash(config_json)
  std::string engine_version;                  ///< must not be empty
  std::optional<std::string> idempotency_key;  ///< a retried submit with the same key returns the first job
  std::optional<std::string> sweep_id;         ///< an existing sweep of the same user
  /// When true and a COMPLETED job of the same user with the same hash, engine version and
  /// byte-identical config exists (never another user's: the cache is per user), the new job is created
  /// COMPLETED at once, with that job's summary and result_dir and cached_from set to the job that actually
  /// ran. One transaction, like any submit.
  bool reuse_cached = false;
  /// When set: refuse with kQuotaExceeded when the user already has this many PENDING jobs (checked
  /// after the idempotency lookup, in the same transaction).
  std::optional<std::int64_t> max_pending{};
};

/// The result of submit.
struct SubmitOutcome {
  JobRecord job;             ///< the new job, or the original one for a seen idempotency key
  bool created_new = false;  ///< false when the idempotency key was seen before
};

/// One config of a sweep.
struct SweepConfig {
  std::string config_json;     ///< canonical config; must not be empty
  std::string config_hash;     ///< empty: configHash(config_json)
  std::string engine_version;  ///< must not be empty
};

/// What to create as a sweep.
struct SweepSubmission {
  std::string user;                            ///< owner; must not be empty
  std::string base_json;                       ///< the request's base config
  std::string grid_json;                       ///< the request's grid
  std::vector<SweepConfig> configs;            ///< one job each, in this order; 1 to kMaxSweepJobs
  std::optional<std::string> idempotency_key;  ///< a retried sweep request returns the first sweep
  bool reuse_cached = false;                   ///< as in JobSubmission, per config
  std::optional<std::int64_t> max_pending{};   ///< as in JobSubmission: PENDING + configs.size() at most this
};

/// Most jobs one sweep may create.
inline constexpr int kMaxSweepJobs = 100000;

/// The result of createSweep.
struct SweepOutcome {
  SweepRecord sweep;            ///< the sweep
  std::vector<JobRecord> jobs;  ///< its jobs, in config order
  bool created_new = false;     ///< false when the idempotency key was seen before
};

/// Filters of list(); unset members match everything.
struct JobFilter {
  std::optional<JobState> state{};        ///< only jobs in this state
  std::optional<std::string> sweep_id{};  ///< only jobs of this sweep
};

/// Most rows one list() call returns.
inline constexpr int kMaxListLimit = 10000;

/// What requestCancel did.
enum class CancelOutcome {
  kCancelled,  ///< the job is CANCELLED now (it was PENDING, or already CANCELLED: cancel is idempotent)
  kRunning,    ///< the job is RUNNING: the cancel is recorded; stop the worker, then call markCancelled
};

/// Result of requestCancel.
struct CancelResult {
  CancelOutcome outcome = CancelOutcome::kCancelled;  ///< see CancelOutcome
  JobRecord job;                                      ///< the job after the call
};

/// What recoverAfterRestart did, by job id (in submission order).
struct RecoveryReport {
  std::vector<std::string> requeued;   ///< RUNNING -> PENDING, attempts kept
  std::vector<std::string> failed;     ///< RUNNING -> FAILED, "interrupted N times" (N = attempts)
  std::vector<std::string> cancelled;  ///< RUNNING with a recorded cancel -> CANCELLED
};

/// Number of jobs per state.
struct StateCounts {
  std::array<std::int64_t, kJobStateCount> by_state{};  ///< indexed by static_cast<int>(JobState)

  /// Jobs in one state.
  std::int64_t of(JobState state) const { return by_state[static_cast<int>(state)]; }
  /// Jobs in all states.
  std::int64_t total() const;
};

/// Sizes reported by checkpoint().
struct WalCheckpoint {
  int wal_frames = 0;           ///< frames in the WAL before the checkpoint
  int checkpointed_frames = 0;  ///< frames copied into the database
};

/// Tunables of open().
struct JobStoreOptions {
  int busy_timeout_ms = 5000;  ///< SQLite busy_timeout [ms] (a read-only tool may hold the lock briefly)
  int max_attempts = 3;        ///< attempts before an interrupted job is FAILED instead of requeued
  std::function<std::int64_t()> clock_ms{};  ///< unix ms clock; empty: std::chrono::system_clock
};

/// File name of the database inside the data directory (plus its -wal and -shm files).
inline constexpr std::string_view kDatabaseFileName = "runout.sqlite";

/// Schema version this build writes (PRAGMA user_version). open() migrates older databases and refuses
/// newer ones.
inline constexpr int kSchemaVersion = 1;

/// The job store. Errors are typed by their code, never by their message: a job or sweep that does not
/// exist and one of another user give the same error (ErrorCode::kNotFound, same message and path), so
/// ids of other users' jobs cannot be probed, and kNotFound means exactly that (isNotFound()); a refused
/// transition or a reused idempotency key is kConflict (isConflict()), a quota kQuotaExceeded, bad input
/// kInvalidArgument or kOutOfRange with its path; SQLite I/O trouble (full disk, busy, corrupt) is kIo,
/// any other SQLite failure kInternal.
class JobStore {
 public:
  /// Opens (creating DATA_DIR and the database when absent), runs PRAGMA quick_check (an error unless
  /// "ok") and migrates the schema. Sets journal_mode
  /// WAL (an error when the file system refuses it), synchronous=FULL, foreign_keys=ON, busy_timeout.
  /// Fails when another JobStore holds DATA_DIR.
  static Result<JobStore> open(const std::filesystem::path& data_dir, JobStoreOptions options = {});

  /// Takes over the connection and the lock; `other` is left closed.
  JobStore(JobStore&& other) noexcept;
  /// Closes this store, then takes over `other`'s connection and lock.
  JobStore& operator=(JobStore&& other) noexcept;
  /// Not copyable: one connection, one owner.
  JobStore(const JobStore&) = delete;
  /// Not copyable.
  JobStore& operator=(const JobStore&) = delete;
  /// Closes the connection and releases the data-directory lock.
  ~JobStore();

  /// Path of the database file.
  const std::filesystem::path& databasePath() const { return db_path_; }

  /// Creates a PENDING job (or a COMPLETED cache hit, see reuse_cached). A seen (user, idempotency key)
  /// returns the original job with created_new = false, whatever its state; the same key with a
  /// different config, engine version or sweep is a conflict error at "/idempotency_key".
  Result<SubmitOutcome> submit(const JobSubmission& submission);

  /// Creates a sweep and all its jobs in one transaction: either all exist afterwards or none (an
  /// invalid config anywhere in the list rolls everything back, counters included).
  Result<SweepOutcome> createSweep(const SweepSubmission& submission);

  /// A sweep of this user (not found for another user's).
  Result<SweepRecord> getSweep(std::string_view sweep_id, std::string_view user);

  /// The earliest-finished COMPLETED job (any user) with this hash and engine version, and, when
  /// config_json is given, byte-identical config. Read only. The job may be another user's: never show
  /// it to the caller as is; submit with reuse_cached gives the caller a job of its own instead.
  Result<std::optional<JobRecord>> findCompletedByHash(std::string_view config_hash,
                                                       std::string_view engine_version,
                                                       std::optional<std::string_view> config_json = {});

  /// Claims the oldest PENDING job (FIFO in submission order, i.e. by created time then id, using the
  /// id counter so a wall-clock step cannot reorder the queue): it becomes RUNNING with attempts+1,
  /// started_ms = now and worker set (empty worker: NULL). nullopt when nothing is pending.
  Result<std::optional<JobRecord>> claimNext(std::string_view worker = {});

  /// The first user (byte order) after `after` with a PENDING job; nullopt when there is none (the
  /// round-robin scheduler then starts again from ""). O(log n) on the jobs_pending_user index.
  Result<std::optional<std::string>> nextPendingUser(std::string_view after);

  /// Claims the oldest PENDING job of one user, as claimNext does for all users.
  Result<std::optional<JobRecord>> claimNextOf(std::string_view user, std::string_view worker = {});

  /// One page of the user's jobs, newest first (by seq, i.e. submission order, descending): those with
  /// seq below `before_seq` (absent: from the newest), in one of `states` (empty: any), of `sweep_id`
  /// when given; at most `limit` (1 to kMaxListLimit). Keyset paging: the cost is the page, not the
  /// user's history. JobRecord::id carries the seq ("j-" + seq).
  Result<std::vector<JobRecord>> listNewest(std::string_view user, const std::vector<JobState>& states,
                                            const std::optional<std::string>& sweep_id,
                                            std::optional<std::int64_t> before_seq, int limit);

  /// Wall time the user's jobs have run [ms]: for every job that started (cache hits excluded), its
  /// latest attempt's start to its end (or now while RUNNING). Earlier interrupted attempts are not
  /// counted (the store keeps only the latest start).
  Result<std::int64_t> usedWallMs(std::string_view user);

  /// RUNNING -> COMPLETED with the summary and the result folder (not empty). A job whose cancel was
  /// requested may still complete: its result exists.
  Result<JobRecord> markCompleted(std::string_view job_id, std::string_view summary_json,
                                  std::string_view result_dir);

  /// RUNNING -> FAILED with a readable reason.
  Result<JobRecord> markFailed(std::string_view job_id, std::string_view error);

  /// The user's cancel: PENDING -> CANCELLED at once; RUNNING -> records cancel_requested_ms and returns
  /// kRunning (state unchanged; the caller stops the worker and calls markCancelled); CANCELLED -> kCancelled
  /// again; COMPLETED/FAILED -> a conflict error. Another user's job: not found.
  Result<CancelResult> requestCancel(std::string_view job_id, std::string_view user);

  /// PENDING or RUNNING -> CANCELLED (the server's call once the worker has stopped).
  Result<JobRecord> markCancelled(std::string_view job_id);

  /// One job of this user.
  Result<JobRecord> get(std::string_view job_id, std::string_view user);

  /// The user's jobs matching the filter, in submission order, from `offset`, at most `limit`
  /// (1 to kMaxListLimit).
  Result<std::vector<JobRecord>> list(std::string_view user, const JobFilter& filter = {}, int limit = 100,
                                      int offset = 0);

  /// A RUNNING job whose attempt the backend lost through no fault of the job (a Slurm node failure or
  /// preemption, a vanished worker): PENDING again with its attempts kept, so it is claimed anew; FAILED
  /// with `reason` and the attempt count once attempts >= max_attempts; CANCELLED when its cancel was
  /// requested. Not RUNNING: a conflict. One transaction.
  Result<JobRecord> requeueAttempt(std::string_view job_id, std::string_view reason);

  /// Call once after open(), before serving: every RUNNING job (its worker died with the previous
  /// server) is requeued to PENDING keeping its attempt count, or FAILED with "interrupted N times"
  /// once attempts >= max_attempts, or CANCELLED when its cancel had been requested. One transaction.
  Result<RecoveryReport> recoverAfterRestart();

  /// Jobs per state, for one user or (nullopt) for everyone.
  Result<StateCounts> counts(std::optional<std::string_view> user = {});

  /// PRAGMA wal_checkpoint(TRUNCATE): copies the WAL into the database and truncates it. Call now and
  /// then (a long-lived reader can otherwise keep the WAL growing).
  Result<WalCheckpoint> checkpoint();

 private:
  JobStore(sqlite3* db, int lock_fd, std::filesystem::path db_path, JobStoreOptions options);
  std::int64_t nowMs() const;
  void close();

  sqlite3* db_ = nullptr;
  int lock_fd_ = -1;
  std::filesystem::path db_path_;
  JobStoreOptions options_;
};

/// True when `error` is the store's "no such job/sweep (for this user)" error (its code, kNotFound).
bool isNotFound(const Error& error);

/// True when `error` is a refused transition or a reused idempotency key (its code, kConflict): the job
/// is already in another state, which a retry does not change.
bool isConflict(const Error& error);

}  // namespace runout::store
