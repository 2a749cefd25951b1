// SQLite job store: see job_store.h for the contract and docs/job-store.md for the schema and policies.
#include "server/store/job_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <limits>
#include <system_error>
#include <utility>
#include <variant>

namespace runout::store {
namespace {

constexpr ErrorCode kNotFoundCode = ErrorCode::kNotFound;
// Not possible in the job's current state, or an idempotency key reused with another request.
constexpr ErrorCode kConflictCode = ErrorCode::kConflict;

// One message for "absent" and "another user's", so ids do not leak.
Error jobNotFound(std::string_view id) {
  return Error{kNotFoundCode, "no job " + std::string(id) + " for this user", "/id"};
}
Error sweepNotFound(std::string_view id) {
  return Error{kNotFoundCode, "no sweep " + std::string(id) + " for this user", "/sweep_id"};
}
Error invalid(std::string message, std::string path = {}) {
  return Error{ErrorCode::kInvalidArgument, std::move(message), std::move(path)};
}

// SQLite failure as an Error: storage trouble is kIo, everything else a bug (kInternal).
Error sqliteError(sqlite3* db, int rc, std::string_view what) {
  const int primary = rc & 0xff;
  const bool io = primary == SQLITE_IOERR || primary == SQLITE_FULL || primary == SQLITE_CANTOPEN ||
                  primary == SQLITE_READONLY || primary == SQLITE_BUSY || primary == SQLITE_LOCKED ||
                  primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB || primary == SQLITE_PERM;
  std::string message = "job store: " + std::string(what) + ": " + sqlite3_errstr(rc);
  if (db != nullptr && sqlite3_errcode(db) == rc) message += " (" + std::string(sqlite3_errmsg(db)) + ")";
  return Error{io ? ErrorCode::kIo : ErrorCode::kInternal, std::move(message), {}};
}

// Bound SQL parameters ?1, ?2, ... (text is copied by SQLite at bind time).
using Arg = std::variant<std::nullptr_t, std::int64_t, std::string_view>;
using Args = std::vector<Arg>;
Arg opt(const std::optional<std::string>& s) { return s ? Arg(std::string_view(*s)) : Arg(nullptr); }

// Owns one prepared statement.
class Stmt {
 public:
  explicit Stmt(sqlite3_stmt* s) : s_(s) {}
  Stmt(Stmt&& o) noexcept : s_(std::exchange(o.s_, nullptr)) {}
  Stmt& operator=(Stmt&&) = delete;
  ~Stmt() { sqlite3_finalize(s_); }
  sqlite3_stmt* get() const { return s_; }

  std::optional<std::string> text(int col) const {
    if (sqlite3_column_type(s_, col) == SQLITE_NULL) return std::nullopt;
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(s_, col));
    return std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(s_, col)));
  }
  std::string str(int col) const { return text(col).value_or(std::string()); }
  std::optional<std::int64_t> i64(int col) const {
    if (sqlite3_column_type(s_, col) == SQLITE_NULL) return std::nullopt;
    return sqlite3_column_int64(s_, col);
  }

 private:
  sqlite3_stmt* s_;
};

Result<Stmt> prepare(sqlite3* db, std::string_view sql, const Args& args) {
  sqlite3_stmt* s = nullptr;
  int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &s, nullptr);
  if (rc != SQLITE_OK) return sqliteError(db, rc, "prepare");
  Stmt stmt(s);
  for (std::size_t i = 0; i < args.size(); ++i) {
    const int k = static_cast<int>(i) + 1;
    if (std::holds_alternative<std::nullptr_t>(args[i])) {
      rc = sqlite3_bind_null(s, k);
    } else if (const auto* n = std::get_if<std::int64_t>(&args[i])) {
      rc = sqlite3_bind_int64(s, k, *n);
    } else {
      const auto v = std::get<std::string_view>(args[i]);
      rc = sqlite3_bind_text64(s, k, v.data(), v.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
    }
    if (rc != SQLITE_OK) return sqliteError(db, rc, "bind");
  }
  return stmt;
}

// Runs a statement to completion; returns the number of rows it changed.
Result<std::int64_t> exec(sqlite3* db, std::string_view sql, const Args& args = {}) {
  auto stmt = prepare(db, sql, args);
  if (!stmt) return stmt.error();
  int rc;
  while ((rc = sqlite3_step(stmt->get())) == SQLITE_ROW) {
  }
  if (rc != SQLITE_DONE) return sqliteError(db, rc, "step");
  return static_cast<std::int64_t>(sqlite3_changes64(db));
}

// Runs a statement and reads every row with `read(stmt)`.
template <class T, class F>
Result<std::vector<T>> rows(sqlite3* db, std::string_view sql, const Args& args, F read) {
  auto stmt = prepare(db, sql, args);
  if (!stmt) return stmt.error();
  std::vector<T> out;
  int rc;
  while ((rc = sqlite3_step(stmt->get())) == SQLITE_ROW) out.push_back(read(*stmt));
  if (rc != SQLITE_DONE) return sqliteError(db, rc, "step");
  return out;
}

// Column list shared by every SELECT/RETURNING of jobs, in the order readJob expects.
constexpr std::string_view kJobColumns =
    "id, user, state, config_json, config_hash, engine_version, sweep_id, idempotency_key, created_ms, "
    "started_ms, finished_ms, attempts, worker, error, result_dir, summary_json, cached_from, "
    "cancel_requested_ms";

std::string selectJobs(std::string_view tail) {
  return "SELECT " + std::string(kJobColumns) + " FROM jobs " + std::string(tail);
}

JobRecord readJob(const Stmt& s) {
  JobRecord j;
  j.id = s.str(0);
  j.user = s.str(1);
  // The CHECK constraint keeps state within the five names.
  j.state = jobStateFromName(s.str(2)).value_or(JobState::kFailed);
  j.config_json = s.str(3);
  j.config_hash = s.str(4);
  j.engine_version = s.str(5);
  j.sweep_id = s.text(6);
  j.idempotency_key = s.text(7);
  j.created_ms = s.i64(8).value_or(0);
  j.started_ms = s.i64(9);
  j.finished_ms = s.i64(10);
  j.attempts = static_cast<int>(s.i64(11).value_or(0));
  j.worker = s.text(12);
  j.error = s.text(13);
  j.result_dir = s.text(14);
  j.summary_json = s.text(15);
  j.cached_from = s.text(16);
  j.cancel_requested_ms = s.i64(17);
  return j;
}

Result<std::vector<JobRecord>> jobRows(sqlite3* db, const std::string& sql, const Args& args) {
  return rows<JobRecord>(db, sql, args, readJob);
}

// The first job row of a query, or nullopt.
Result<std::optional<JobRecord>> oneJob(sqlite3* db, const std::string& sql, const Args& args) {
  auto r = jobRows(db, sql, args);
  if (!r) return r.error();
  if (r->empty()) return std::optional<JobRecord>();
  return std::optional<JobRecord>(std::move(r->front()));
}

constexpr std::string_view kSweepColumns =
    "id, user, created_ms, base_json, grid_json, n_jobs, idempotency_key";

SweepRecord readSweep(const Stmt& s) {
  return SweepRecord{s.str(0), s.str(1), s.i64(2).value_or(0),
                     s.str(3), s.str(4), static_cast<int>(s.i64(5).value_or(0)),
                     s.text(6)};
}

// Runs `body` inside BEGIN IMMEDIATE ... COMMIT (ROLLBACK when it returns an error or COMMIT fails).
// IMMEDIATE takes the write lock up front, so a read-modify-write never fails half way with SQLITE_BUSY.
template <class F>
auto transaction(sqlite3* db, F&& body) -> decltype(body()) {
  if (auto b = exec(db, "BEGIN IMMEDIATE"); !b) return b.error();
  auto result = body();
  if (result) {
    auto c = exec(db, "COMMIT");
    if (c) return result;
    exec(db, "ROLLBACK");  // no-op when COMMIT already rolled back
    return c.error();
  }
  exec(db, "ROLLBACK");
  return result;
}

// Next value of a named counter (inside the caller's transaction).
Result<std::int64_t> nextCounter(sqlite3* db, std::string_view name) {
  auto r = rows<std::int64_t>(db, "UPDATE counters SET value = value + 1 WHERE name = ?1 RETURNING value",
                              {name}, [](const Stmt& s) { return s.i64(0).value_or(0); });
  if (!r) return r.error();
  if (r->size() != 1)
    return Error{ErrorCode::kInternal, "job store: counter missing: " + std::string(name), {}};
  return r->front();
}

std::string formatId(char prefix, std::int64_t n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%c-%08lld", prefix, static_cast<long long>(n));
  return buf;
}

// Schema migrations: migration i takes user_version i to i+1, in the same transaction as the new
// user_version. Append, never edit, once released.
constexpr std::string_view kMigrations[] = {
    R"sql(
CREATE TABLE counters(name TEXT PRIMARY KEY, value INTEGER NOT NULL) STRICT;
INSERT INTO counters(name, value) VALUES ('job', 0), ('sweep', 0);
CREATE TABLE sweeps(
  id TEXT PRIMARY KEY,
  user TEXT NOT NULL,
  created_ms INTEGER NOT NULL,
  base_json TEXT NOT NULL,
  grid_json TEXT NOT NULL,
  n_jobs INTEGER NOT NULL CHECK (n_jobs >= 0),
  idempotency_key TEXT
) STRICT;
CREATE UNIQUE INDEX sweeps_user_key ON sweeps(user, idempotency_key) WHERE idempotency_key IS NOT NULL;
CREATE TABLE jobs(
  seq INTEGER PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  user TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('PENDING', 'RUNNING', 'COMPLETED', 'FAILED', 'CANCELLED')),
  config_json TEXT NOT NULL,
  config_hash TEXT NOT NULL,
  engine_version TEXT NOT NULL,
  sweep_id TEXT REFERENCES sweeps(id),
  idempotency_key TEXT,
  created_ms INTEGER NOT NULL,
  started_ms INTEGER,
  finished_ms INTEGER,
  attempts INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),
  worker TEXT,
  error TEXT,
  result_dir TEXT,
  summary_json TEXT,
  cached_from TEXT REFERENCES jobs(id),
  cancel_requested_ms INTEGER
) STRICT;
CREATE UNIQUE INDEX jobs_user_key ON jobs(user, idempotency_key) WHERE idempotency_key IS NOT NULL;
CREATE INDEX jobs_queue ON jobs(state, seq);
CREATE INDEX jobs_user ON jobs(user, state, seq);
CREATE INDEX jobs_sweep ON jobs(sweep_id, seq) WHERE sweep_id IS NOT NULL;
CREATE INDEX jobs_cache ON jobs(config_hash, engine_version, finished_ms) WHERE state = 'COMPLETED';
)sql",
};
constexpr int kMigrationCount = static_cast<int>(std::size(kMigrations));
static_assert(kMigrationCount == kSchemaVersion, "one migration per schema version");

Result<int> userVersion(sqlite3* db) {
  auto v = rows<int>(db, "PRAGMA user_version", {}, [](const Stmt& s) { return int(s.i64(0).value_or(0)); });
  if (!v) return v.error();
  return v->empty() ? 0 : v->front();
}

Result<bool> migrate(sqlite3* db) {
  auto current = userVersion(db);
  if (!current) return current.error();
  if (*current > kSchemaVersion) {
    return Error{ErrorCode::kInvalidArgument,
                 "job store: database schema version " + std::to_string(*current) +
                     " is newer than this build supports (" + std::to_string(kSchemaVersion) + ")",
                 {}};
  }
  for (int v = *current; v < kSchemaVersion; ++v) {
    auto done = transaction(db, [&]() -> Result<bool> {
      char* err = nullptr;
      const std::string sql = std::string(kMigrations[v]) + "PRAGMA user_version = " + std::to_string(v + 1);
      const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
      sqlite3_free(err);
      if (rc != SQLITE_OK) return sqliteError(db, rc, "schema migration " + std::to_string(v + 1));
      return true;
    });
    if (!done) return done.error();
  }
  return true;
}

Result<std::string> pragmaText(sqlite3* db, std::string_view sql) {
  auto r = rows<std::string>(db, sql, {}, [](const Stmt& s) { return s.str(0); });
  if (!r) return r.error();
  return r->empty() ? std::string() : r->front();
}

// Fields common to submit and sweep jobs.
Result<bool> checkConfig(std::string_view config_json, std::string_view engine_version,
                         const std::string& path) {
  if (config_json.empty()) return invalid("config must not be empty", path + "/config");
  if (engine_version.empty()) return invalid("engine version must not be empty", path + "/engine_version");
  return true;
}

struct NewJob {
  std::string_view user, config_json, config_hash, engine_version;
  const std::optional<std::string>* idempotency_key;
  const std::optional<std::string>* sweep_id;
  bool reuse_cached;
};

// Inserts one job inside the caller's transaction (a cache hit is inserted COMPLETED).
Result<JobRecord> insertJob(sqlite3* db, const NewJob& n, std::int64_t now) {
  std::optional<JobRecord> hit;
  if (n.reuse_cached) {
    // Per user (docs/server.md "The result cache"): another user's run is never reused, so a submit's
    // reply cannot tell its caller that somebody else ran this config.
    auto h = oneJob(db,
                    selectJobs("WHERE state = 'COMPLETED' AND config_hash = ?1 AND engine_version = ?2"
                               " AND config_json = ?3 AND user = ?4 ORDER BY finished_ms, seq LIMIT 1"),
                    {n.config_hash, n.engine_version, n.config_json, n.user});
    if (!h) return h.error();
    hit = std::move(*h);
  }
  auto seq = nextCounter(db, "job");
  if (!seq) return seq.error();
  const std::string id = formatId('j', *seq);
  const std::string insert =
      "INSERT INTO jobs(seq, id, user, state, config_json, config_hash, engine_version,"
      " sweep_id, idempotency_key, created_ms, started_ms, finished_ms, result_dir,"
      " summary_json, cached_from) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10,"
      " ?11, ?12, ?13, ?14, ?15) RETURNING " +
      std::string(kJobColumns);
  Result<std::optional<JobRecord>> row = std::optional<JobRecord>();
  if (hit) {
    const std::string root = hit->cached_from.value_or(hit->id);
    row = oneJob(
        db, insert,
        {*seq, id, n.user, "COMPLETED", n.config_json, n.config_hash, n.engine_version, opt(*n.sweep_id),
         opt(*n.idempotency_key), now, now, now, opt(hit->result_dir), opt(hit->summary_json), root});
  } else {
    row =
        oneJob(db, insert,
               {*seq, id, n.user, "PENDING", n.config_json, n.config_hash, n.engine_version, opt(*n.sweep_id),
                opt(*n.idempotency_key), now, nullptr, nullptr, nullptr, nullptr, nullptr});
  }
  if (!row) return row.error();
  if (!row->has_value()) return Error{ErrorCode::kInternal, "job store: insert returned no row", {}};
  return std::move(**row);
}

// Reads a job (inside the caller's transaction); not found when absent or, with a user, not theirs.
Result<JobRecord> loadJob(sqlite3* db, std::string_view id, std::optional<std::string_view> user) {
  auto j = oneJob(db, selectJobs("WHERE id = ?1"), {id});
  if (!j) return j.error();
  if (!j->has_value() || (user && (*j)->user != *user)) return jobNotFound(id);
  return std::move(**j);
}

// The queued-jobs quota, checked inside the submit transaction after the idempotency lookup (a retried
// submit of a job that exists is never refused by it): the user's PENDING jobs plus `adding` must stay
// within `max_pending`.
Result<bool> checkPendingQuota(sqlite3* db, const std::string& user, std::optional<std::int64_t> max_pending,
                               std::int64_t adding) {
  if (!max_pending) return true;
  auto n = rows<std::int64_t>(db, "SELECT count(*) FROM jobs WHERE user = ?1 AND state = 'PENDING'", {user},
                              [](const Stmt& st) { return st.i64(0).value_or(0); });
  if (!n) return n.error();
  const std::int64_t queued = n->empty() ? 0 : n->front();
  if (queued + adding > *max_pending) {
    return Error{ErrorCode::kQuotaExceeded,
                 "quota exceeded: user " + user + " has " + std::to_string(queued) + " queued job(s); " +
                     std::to_string(adding) + " more would pass the limit of " +
                     std::to_string(*max_pending) + " queued jobs per user (--quota-queued-jobs)",
                 ""};
  }
  return true;
}

Error conflict(std::string message, std::string path) {
  return Error{kConflictCode, std::move(message), std::move(path)};
}

Error refusedTransition(const JobRecord& j, JobState to) {
  return conflict("job " + j.id + " is " + std::string(jobStateName(j.state)) + "; it cannot become " +
                      std::string(jobStateName(to)),
                  "/id");
}

// Moves a job to `to` (validated against its current state), applying `set` (an SQL SET tail with
// parameters ?2...) in the same UPDATE. Inside the caller's transaction.
Result<JobRecord> transition(sqlite3* db, std::string_view id, JobState to, const std::string& set,
                             const Args& args) {
  auto j = loadJob(db, id, std::nullopt);
  if (!j) return j.error();
  if (!isValidTransition(j->state, to)) return refusedTransition(*j, to);
  Args all{id};
  all.insert(all.end(), args.begin(), args.end());
  auto r = jobRows(db,
                   "UPDATE jobs SET state = '" + std::string(jobStateName(to)) + "'" + set +
                       " WHERE id = ?1 RETURNING " + std::string(kJobColumns),
                   all);
  if (!r) return r.error();
  if (r->empty()) return jobNotFound(id);
  return std::move(r->front());
}

}  // namespace

std::string fnv1a64Hex(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string configHash(std::string_view canonical_config_json) { return fnv1a64Hex(canonical_config_json); }

std::int64_t StateCounts::total() const {
  std::int64_t t = 0;
  for (const auto n : by_state) t += n;
  return t;
}

bool isNotFound(const Error& error) { return error.code == kNotFoundCode; }

bool isConflict(const Error& error) { return error.code == kConflictCode; }

// ---------------------------------------------------------------------------------------------------
// Lifetime

JobStore::JobStore(sqlite3* db, int lock_fd, std::filesystem::path db_path, JobStoreOptions options)
    : db_(db), lock_fd_(lock_fd), db_path_(std::move(db_path)), options_(std::move(options)) {}

JobStore::JobStore(JobStore&& o) noexcept
    : db_(std::exchange(o.db_, nullptr)),
      lock_fd_(std::exchange(o.lock_fd_, -1)),
      db_path_(std::move(o.db_path_)),
      options_(std::move(o.options_)) {}

JobStore& JobStore::operator=(JobStore&& o) noexcept {
  if (this != &o) {
    close();
    db_ = std::exchange(o.db_, nullptr);
    lock_fd_ = std::exchange(o.lock_fd_, -1);
    db_path_ = std::move(o.db_path_);
    options_ = std::move(o.options_);
  }
  return *this;
}

JobStore::~JobStore() { close(); }

void JobStore::close() {
  if (db_ != nullptr) sqlite3_close_v2(db_);
  db_ = nullptr;
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
  lock_fd_ = -1;
}

std::int64_t JobStore::nowMs() const {
  if (options_.clock_ms) return options_.clock_ms();
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

namespace {
/// SQLite's page cache per store connection [KiB] (PRAGMA cache_size = -N): the cap of the store's memory
/// that grows with the database. 2 MiB is SQLite's usual default; a status or list touches a few pages of
/// the indexes and rows, so a larger cache buys little for a server that must stay small.
constexpr int kPageCacheKiB = 2048;
}  // namespace

Result<JobStore> JobStore::open(const std::filesystem::path& data_dir, JobStoreOptions options) {
  if (options.max_attempts < 1) return Error{ErrorCode::kOutOfRange, "max_attempts must be at least 1", {}};
  std::error_code ec;
  std::filesystem::create_directories(data_dir, ec);
  if (ec)
    return Error{ErrorCode::kIo, "job store: cannot create " + data_dir.string() + ": " + ec.message(), {}};

  const std::filesystem::path lock_path = data_dir / "store.lock";
  const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) {
    return Error{
        ErrorCode::kIo, "job store: cannot open " + lock_path.string() + ": " + std::strerror(errno), {}};
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    ::close(fd);
    return Error{ErrorCode::kIo,
                 "job store: " + data_dir.string() + " is in use by another job store (" + std::strerror(e) +
                     "); one server per data directory",
                 {}};
  }

  const std::filesystem::path db_path = data_dir / std::string(kDatabaseFileName);
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(db_path.c_str(), &db,
                                 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  // From here the store owns db and fd, so every early return closes both.
  JobStore store(db, fd, db_path, std::move(options));
  if (rc != SQLITE_OK) return sqliteError(db, rc, "open " + db_path.string());
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, store.options_.busy_timeout_ms);

  auto mode = pragmaText(db, "PRAGMA journal_mode = WAL");
  if (!mode) return mode.error();
  if (*mode != "wal") {
    return Error{
        ErrorCode::kIo,
        "job store: the file system refused WAL mode (got '" + *mode + "'); use a local disk, not NFS",
        {}};
  }
  // The page cache is the store's only memory that grows with the jobs stored: set here rather than left
  // to the build's default (SQLITE_DEFAULT_CACHE_SIZE, which a distribution may change), so runoutd's RSS
  // has a known cap (docs/job-store.md, "Files and settings"; bench/soak.py fills it before measuring).
  const std::string cache_size = "PRAGMA cache_size = -" + std::to_string(kPageCacheKiB);
  for (const char* pragma : {"PRAGMA synchronous = FULL", "PRAGMA foreign_keys = ON", cache_size.c_str()}) {
    if (auto p = exec(db, pragma); !p) return p.error();
  }
  // foreign_keys is silently ignored when unsupported; check that it took.
  auto fk = pragmaText(db, "PRAGMA foreign_keys");
  if (!fk) return fk.error();
  if (*fk != "1") return Error{ErrorCode::kInternal, "job store: SQLite refused foreign_keys=ON", {}};

  // A damaged database is refused at the start rather than found out by a failing request later.
  auto check = pragmaText(db, "PRAGMA quick_check");
  if (!check || *check != "ok") {
    return Error{ErrorCode::kIo,
                 "job store: PRAGMA quick_check of " + db_path.string() +
                     " failed (a damaged database; restore it from a backup): " +
                     (check ? *check : check.error().message),
                 {}};
  }
  if (auto m = migrate(db); !m) return m.error();
  // Indexes are derived data: created here when missing instead of in a numbered migration, so a store
  // written by an older build gains them without a schema version. jobs_user_seq serves list pages
  // newest first (keyset on seq); jobs_pending_user the round-robin claim over users (claimNextOf,
  // nextPendingUser): both are O(log n) per call.
  if (auto i = exec(db, "CREATE INDEX IF NOT EXISTS jobs_user_seq ON jobs(user, seq)"); !i) return i.error();
  if (auto i =
          exec(db, "CREATE INDEX IF NOT EXISTS jobs_pending_user ON jobs(user, seq) WHERE state = 'PENDING'");
      !i) {
    return i.error();
  }
  return store;
}

// ---------------------------------------------------------------------------------------------------
// Submission

Result<SubmitOutcome> JobStore::submit(const JobSubmission& sub) {
  if (sub.user.empty()) return invalid("user must not be empty", "/user");
  if (auto c = checkConfig(sub.config_json, sub.engine_version, ""); !c) return c.error();
  if (sub.idempotency_key && sub.idempotency_key->empty()) {
    return invalid("idempotency key must not be empty when given", "/idempotency_key");
  }
  const std::string hash = sub.config_hash.empty() ? configHash(sub.config_json) : sub.config_hash;
  const std::int64_t now = nowMs();
  return transaction(db_, [&]() -> Result<SubmitOutcome> {
    if (sub.idempotency_key) {
      auto seen = oneJob(db_, selectJobs("WHERE user = ?1 AND idempotency_key = ?2"),
                         {sub.user, *sub.idempotency_key});
      if (!seen) return seen.error();
      if (seen->has_value()) {
        const JobRecord& j = **seen;
        if (j.config_json != sub.config_json || j.engine_version != sub.engine_version ||
            j.sweep_id != sub.sweep_id) {
          return conflict("idempotency key '" + *sub.idempotency_key + "' was already used for job " + j.id +
                              " with a different config, engine version or sweep",
                          "/idempotency_key");
        }
        return SubmitOutcome{std::move(**seen), false};
      }
    }
    if (auto q = checkPendingQuota(db_, sub.user, sub.max_pending, 1); !q) return q.error();
    if (sub.sweep_id) {
      auto owner = rows<std::string>(db_, "SELECT user FROM sweeps WHERE id = ?1", {*sub.sweep_id},
                                     [](const Stmt& s) { return s.str(0); });
      if (!owner) return owner.error();
      if (owner->empty() || owner->front() != sub.user) return sweepNotFound(*sub.sweep_id);
      if (auto n = exec(db_, "UPDATE sweeps SET n_jobs = n_jobs + 1 WHERE id = ?1", {*sub.sweep_id}); !n) {
        return n.error();
      }
    }
    auto job = insertJob(db_,
                         NewJob{sub.user, sub.config_json, hash, sub.engine_version, &sub.idempotency_key,
                                &sub.sweep_id, sub.reuse_cached},
                         now);
    if (!job) return job.error();
    return SubmitOutcome{std::move(*job), true};
  });
}

Result<SweepOutcome> JobStore::createSweep(const SweepSubmission& sub) {
  if (sub.user.empty()) return invalid("user must not be empty", "/user");
  if (sub.configs.empty()) return invalid("a sweep needs at least one config", "/configs");
  if (sub.configs.size() > static_cast<std::size_t>(kMaxSweepJobs)) {
    return Error{ErrorCode::kLimitExceeded,
                 "a sweep may create at most " + std::to_string(kMaxSweepJobs) + " jobs, got " +
                     std::to_string(sub.configs.size()),
                 "/configs"};
  }
  if (sub.idempotency_key && sub.idempotency_key->empty()) {
    return invalid("idempotency key must not be empty when given", "/idempotency_key");
  }
  const std::int64_t now = nowMs();
  return transaction(db_, [&]() -> Result<SweepOutcome> {
    if (sub.idempotency_key) {
      auto seen = rows<SweepRecord>(
          db_,
          "SELECT " + std::string(kSweepColumns) + " FROM sweeps WHERE user = ?1 AND idempotency_key = ?2",
          {sub.user, *sub.idempotency_key}, readSweep);
      if (!seen) return seen.error();
      if (!seen->empty()) {
        SweepRecord sweep = std::move(seen->front());
        auto jobs = jobRows(db_, selectJobs("WHERE sweep_id = ?1 ORDER BY seq"), {sweep.id});
        if (!jobs) return jobs.error();
        return SweepOutcome{std::move(sweep), std::move(*jobs), false};
      }
    }
    if (auto q =
            checkPendingQuota(db_, sub.user, sub.max_pending, static_cast<std::int64_t>(sub.configs.size()));
        !q) {
      return q.error();
    }
    auto seq = nextCounter(db_, "sweep");
    if (!seq) return seq.error();
    const std::optional<std::string> sweep_id = formatId('s', *seq);
    auto sweep = rows<SweepRecord>(db_,
                                   "INSERT INTO sweeps(id, user, created_ms, base_json, grid_json, n_jobs,"
                                   " idempotency_key) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) RETURNING " +
                                       std::string(kSweepColumns),
                                   {*sweep_id, sub.user, now, sub.base_json, sub.grid_json,
                                    static_cast<std::int64_t>(sub.configs.size()), opt(sub.idempotency_key)},
                                   readSweep);
    if (!sweep) return sweep.error();
    SweepOutcome out{std::move(sweep->front()), {}, true};
    out.jobs.reserve(sub.configs.size());
    const std::optional<std::string> no_key;
    for (std::size_t i = 0; i < sub.configs.size(); ++i) {
      const SweepConfig& c = sub.configs[i];
      // Validated here, after earlier inserts, so that a bad config anywhere exercises the rollback.
      if (auto ok = checkConfig(c.config_json, c.engine_version, "/configs/" + std::to_string(i)); !ok) {
        return ok.error();
      }
      const std::string hash = c.config_hash.empty() ? configHash(c.config_json) : c.config_hash;
      auto job = insertJob(
          db_, NewJob{sub.user, c.config_json, hash, c.engine_version, &no_key, &sweep_id, sub.reuse_cached},
          now);
      if (!job) return job.error();
      out.jobs.push_back(std::move(*job));
    }
    return out;
  });
}

Result<SweepRecord> JobStore::getSweep(std::string_view sweep_id, std::string_view user) {
  auto r = rows<SweepRecord>(db_, "SELECT " + std::string(kSweepColumns) + " FROM sweeps WHERE id = ?1",
                             {sweep_id}, readSweep);
  if (!r) return r.error();
  if (r->empty() || r->front().user != user) return sweepNotFound(sweep_id);
  return std::move(r->front());
}

Result<std::optional<JobRecord>> JobStore::findCompletedByHash(std::string_view config_hash,
                                                               std::string_view engine_version,
                                                               std::optional<std::string_view> config_json) {
  const std::string base =
      selectJobs("WHERE state = 'COMPLETED' AND config_hash = ?1 AND engine_version = ?2");
  if (config_json) {
    return oneJob(db_, base + " AND config_json = ?3 ORDER BY finished_ms, seq LIMIT 1",
                  {config_hash, engine_version, *config_json});
  }
  return oneJob(db_, base + " ORDER BY finished_ms, seq LIMIT 1", {config_hash, engine_version});
}

// ---------------------------------------------------------------------------------------------------
// Transitions

Result<std::optional<JobRecord>> JobStore::claimNext(std::string_view worker) {
  const std::int64_t now = nowMs();
  const Arg w = worker.empty() ? Arg(nullptr) : Arg(worker);
  return transaction(db_, [&]() -> Result<std::optional<JobRecord>> {
    // One statement: select and update cannot be split by another writer.
    return oneJob(
        db_,
        "UPDATE jobs SET state = 'RUNNING', attempts = attempts + 1, started_ms = ?1, worker = ?2"
        " WHERE seq = (SELECT seq FROM jobs WHERE state = 'PENDING' ORDER BY seq LIMIT 1) RETURNING " +
            std::string(kJobColumns),
        {now, w});
  });
}

Result<JobRecord> JobStore::markCompleted(std::string_view job_id, std::string_view summary_json,
                                          std::string_view result_dir) {
  if (result_dir.empty()) return invalid("a completed job needs its result folder", "/result_dir");
  const std::int64_t now = nowMs();
  return transaction(db_, [&]() -> Result<JobRecord> {
    return transition(db_, job_id, JobState::kCompleted,
                      ", summary_json = ?2, result_dir = ?3, finished_ms = ?4, worker = NULL",
                      {summary_json, result_dir, now});
  });
}

Result<JobRecord> JobStore::markFailed(std::string_view job_id, std::string_view error) {
  if (error.empty()) return invalid("a failed job needs a reason", "/error");
  const std::int64_t now = nowMs();
  return transaction(db_, [&]() -> Result<JobRecord> {
    return transition(db_, job_id, JobState::kFailed, ", error = ?2, finished_ms = ?3, worker = NULL",
                      {error, now});
  });
}

Result<CancelResult> JobStore::requestCancel(std::string_view job_id, std::string_view user) {
  const std::int64_t now = nowMs();
  return transaction(db_, [&]() -> Result<CancelResult> {
    auto j = loadJob(db_, job_id, user);
    if (!j) return j.error();
    switch (j->state) {
      case JobState::kCancelled:
        return CancelResult{CancelOutcome::kCancelled, std::move(*j)};
      case JobState::kPending: {
        auto c = transition(db_, job_id, JobState::kCancelled, ", finished_ms = ?2", {now});
        if (!c) return c.error();
        return CancelResult{CancelOutcome::kCancelled, std::move(*c)};
      }
      case JobState::kRunning: {
        // Recorded so that a restart before markCancelled does not rerun a job its owner cancelled.
        auto r =
            oneJob(db_,
                   "UPDATE jobs SET cancel_requested_ms = coalesce(cancel_requested_ms, ?2) WHERE id = ?1"
                   " RETURNING " +
                       std::string(kJobColumns),
                   {job_id, now});
        if (!r) return r.error();
        if (!r->has_value()) return jobNotFound(job_id);
        return CancelResult{CancelOutcome::kRunning, std::move(**r)};
      }
      default:
        return refusedTransition(*j, JobState::kCancelled);
    }
  });
}

Result<JobRecord> JobStore::markCancelled(std::string_view job_id) {
  const std::int64_t now = nowMs();
  return transaction(db_, [&]() -> Result<JobRecord> {
    return transition(db_, job_id, JobState::kCancelled, ", finished_ms = ?2, worker = NULL", {now});
  });
}

Result<JobRecord> JobStore::requeueAttempt(std::string_view job_id, std::string_view reason) {
  const std::int64_t now = nowMs();
  const std::int64_t max_attempts = options_.max_attempts;
  return transaction(db_, [&]() -> Result<JobRecord> {
    auto j = loadJob(db_, job_id, std::nullopt);
    if (!j) return j.error();
    if (j->state == JobState::kRunning && j->cancel_requested_ms) {
      return transition(db_, job_id, JobState::kCancelled, ", finished_ms = ?2, worker = NULL", {now});
    }
    if (j->state == JobState::kRunning && j->attempts >= max_attempts) {
      const std::string error = std::string(reason) + " (attempt " + std::to_string(j->attempts) + " of " +
                                std::to_string(max_attempts) + ", none left)";
      return transition(db_, job_id, JobState::kFailed, ", error = ?2, finished_ms = ?3, worker = NULL",
                        {std::string_view(error), now});
    }
    return transition(db_, job_id, JobState::kPending, ", worker = NULL", {});
  });
}

Result<RecoveryReport> JobStore::recoverAfterRestart() {
  const std::int64_t now = nowMs();
  const std::int64_t max_attempts = options_.max_attempts;
  return transaction(db_, [&]() -> Result<RecoveryReport> {
    RecoveryReport report;
    auto running = jobRows(db_, selectJobs("WHERE state = 'RUNNING' ORDER BY seq"), {});
    if (!running) return running.error();
    for (const JobRecord& j : *running) {
      Result<JobRecord> moved = Error{};
      if (j.cancel_requested_ms) {
        moved = transition(db_, j.id, JobState::kCancelled, ", finished_ms = ?2, worker = NULL", {now});
        if (moved) report.cancelled.push_back(j.id);
      } else if (j.attempts >= max_attempts) {
        const std::string reason = "interrupted " + std::to_string(j.attempts) + " times";
        moved = transition(db_, j.id, JobState::kFailed, ", error = ?2, finished_ms = ?3, worker = NULL",
                           {std::string_view(reason), now});
        if (moved) report.failed.push_back(j.id);
      } else {
        moved = transition(db_, j.id, JobState::kPending, ", worker = NULL", {});
        if (moved) report.requeued.push_back(j.id);
      }
      if (!moved) return moved.error();
    }
    return report;
  });
}

// ---------------------------------------------------------------------------------------------------
// Queries

Result<JobRecord> JobStore::get(std::string_view job_id, std::string_view user) {
  return loadJob(db_, job_id, user);
}

Result<std::vector<JobRecord>> JobStore::list(std::string_view user, const JobFilter& filter, int limit,
                                              int offset) {
  if (limit < 1 || limit > kMaxListLimit) {
    return Error{ErrorCode::kOutOfRange, "limit must be in [1, " + std::to_string(kMaxListLimit) + "]",
                 "/limit"};
  }
  if (offset < 0) return Error{ErrorCode::kOutOfRange, "offset must be >= 0", "/offset"};
  const Arg state = filter.state ? Arg(jobStateName(*filter.state)) : Arg(nullptr);
  return jobRows(db_,
                 selectJobs("WHERE user = ?1 AND (?2 IS NULL OR state = ?2) AND (?3 IS NULL OR sweep_id = ?3)"
                            " ORDER BY seq LIMIT ?4 OFFSET ?5"),
                 {user, state, opt(filter.sweep_id), static_cast<std::int64_t>(limit),
                  static_cast<std::int64_t>(offset)});
}

Result<StateCounts> JobStore::counts(std::optional<std::string_view> user) {
  const Arg u = user ? Arg(*user) : Arg(nullptr);
  struct Row {
    std::string state;
    std::int64_t n;
  };
  auto r = rows<Row>(db_, "SELECT state, count(*) FROM jobs WHERE ?1 IS NULL OR user = ?1 GROUP BY state",
                     {u}, [](const Stmt& s) {
                       return Row{s.str(0), s.i64(1).value_or(0)};
                     });
  if (!r) return r.error();
  StateCounts c;
  for (const Row& row : *r) {
    if (auto s = jobStateFromName(row.state)) c.by_state[static_cast<int>(*s)] = row.n;
  }
  return c;
}

Result<WalCheckpoint> JobStore::checkpoint() {
  int log = 0;
  int done = 0;
  const int rc = sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_TRUNCATE, &log, &done);
  if (rc != SQLITE_OK) return sqliteError(db_, rc, "wal checkpoint");
  return WalCheckpoint{log, done};
}

}  // namespace runout::store

// ---------------------------------------------------------------------------------------------------
// Fair share and paging (docs/server.md, "Quotas and fair share")

namespace runout::store {

Result<std::optional<std::string>> JobStore::nextPendingUser(std::string_view after) {
  auto r = rows<std::string>(
      db_, "SELECT user FROM jobs WHERE state = 'PENDING' AND user > ?1 ORDER BY user LIMIT 1", {after},
      [](const Stmt& s) { return s.str(0); });
  if (!r) return r.error();
  if (r->empty()) return std::optional<std::string>{};
  return std::optional<std::string>(r->front());
}

Result<std::optional<JobRecord>> JobStore::claimNextOf(std::string_view user, std::string_view worker) {
  const std::int64_t now = nowMs();
  const Arg w = worker.empty() ? Arg(nullptr) : Arg(worker);
  return transaction(db_, [&]() -> Result<std::optional<JobRecord>> {
    return oneJob(
        db_,
        "UPDATE jobs SET state = 'RUNNING', attempts = attempts + 1, started_ms = ?1, worker = ?2"
        " WHERE seq = (SELECT seq FROM jobs WHERE state = 'PENDING' AND user = ?3 ORDER BY seq LIMIT 1)"
        " RETURNING " +
            std::string(kJobColumns),
        {now, w, user});
  });
}

Result<std::vector<JobRecord>> JobStore::listNewest(std::string_view user,
                                                    const std::vector<JobState>& states,
                                                    const std::optional<std::string>& sweep_id,
                                                    std::optional<std::int64_t> before_seq, int limit) {
  if (limit < 1 || limit > kMaxListLimit) {
    return Error{ErrorCode::kOutOfRange, "limit must be in [1, " + std::to_string(kMaxListLimit) + "]",
                 "/limit"};
  }
  // One state: the (user, state, seq) index; a sweep: (sweep_id, seq); otherwise (user, seq) scanned
  // backwards, filtering: a page costs its rows plus the rows it skips, never the whole history.
  std::string in = "''";
  if (!states.empty()) {
    in.clear();
    for (JobState st : states) in += (in.empty() ? "'" : ",'") + std::string(jobStateName(st)) + "'";
  }
  const std::string sql = selectJobs("WHERE user = ?1 AND seq < ?2 AND (?3 IS NULL OR sweep_id = ?3)" +
                                     std::string(states.empty() ? "" : " AND state IN (" + in + ")") +
                                     " ORDER BY seq DESC LIMIT ?4");
  return jobRows(db_, sql,
                 {user, before_seq.value_or(std::numeric_limits<std::int64_t>::max()), opt(sweep_id),
                  static_cast<std::int64_t>(limit)});
}

Result<std::int64_t> JobStore::usedWallMs(std::string_view user) {
  const std::int64_t now = nowMs();
  auto r = rows<std::int64_t>(
      db_,
      "SELECT coalesce(sum(max(0, coalesce(finished_ms, ?2) - started_ms)), 0) FROM jobs"
      " WHERE user = ?1 AND started_ms IS NOT NULL AND cached_from IS NULL AND state <> 'PENDING'",
      {user, now}, [](const Stmt& s) { return s.i64(0).value_or(0); });
  if (!r) return r.error();
  return r->empty() ? 0 : r->front();
}

}  // namespace runout::store
