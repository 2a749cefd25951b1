// Tests of server/store: the SQLite job store (docs/job-store.md).
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "server/store/job_store.h"

namespace runout::store {
namespace {

namespace fs = std::filesystem;

class JobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/runout-store-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  JobStore openStore(JobStoreOptions options = {}) {
    auto s = JobStore::open(dir_, std::move(options));
    if (!s) ADD_FAILURE() << s.error().describe();
    return std::move(s.value());
  }

  static JobSubmission job(std::string user, std::string config, std::optional<std::string> key = {}) {
    JobSubmission s;
    s.user = std::move(user);
    s.config_json = std::move(config);
    s.engine_version = "0.1.0";
    s.idempotency_key = std::move(key);
    return s;
  }

  static JobRecord submitOk(JobStore& store, const JobSubmission& s) {
    auto r = store.submit(s);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().describe());
    return r.ok() ? r->job : JobRecord{};
  }

  static JobRecord claimOk(JobStore& store) {
    auto r = store.claimNext("w1");
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().describe());
    EXPECT_TRUE(r.ok() && r->has_value());
    return (r.ok() && r->has_value()) ? **r : JobRecord{};
  }

  fs::path dir_;
};

TEST(ConfigHash, Fnv1a64KnownVectors) {
  // Reference values of FNV-1a 64 (draft-eastlake-fnv test vectors).
  EXPECT_EQ(fnv1a64Hex(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a64Hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(fnv1a64Hex("foobar"), "85944171f73967e8");
  EXPECT_EQ(configHash("{\"seed\":1}"), fnv1a64Hex("{\"seed\":1}"));
  EXPECT_NE(configHash("{\"seed\":1}"), configHash("{\"seed\":2}"));
}

TEST(JobStateNames, RoundTripAndTransitionTable) {
  for (int i = 0; i < kJobStateCount; ++i) {
    const auto s = static_cast<JobState>(i);
    EXPECT_EQ(jobStateFromName(jobStateName(s)), s);
  }
  EXPECT_FALSE(jobStateFromName("pending").has_value());
  EXPECT_TRUE(isValidTransition(JobState::kPending, JobState::kRunning));
  EXPECT_FALSE(isValidTransition(JobState::kCompleted, JobState::kRunning));
  EXPECT_FALSE(isValidTransition(JobState::kCancelled, JobState::kPending));
  EXPECT_FALSE(isValidTransition(JobState::kPending, JobState::kCompleted));
  EXPECT_FALSE(isValidTransition(JobState::kPending, JobState::kFailed));
  // The store's enum is the wire's (one enum, one table): no name conversion in between.
  static_assert(std::is_same_v<JobState, proto::JobState>);
}

TEST_F(JobStoreTest, OpenUsesWalAndMigratesSchema) {
  { JobStore store = openStore(); }
  sqlite3* db = nullptr;
  ASSERT_EQ(
      sqlite3_open_v2((dir_ / std::string(kDatabaseFileName)).c_str(), &db, SQLITE_OPEN_READONLY, nullptr),
      SQLITE_OK);
  auto scalar = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &s, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_step(s), SQLITE_ROW);
    std::string v = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
    sqlite3_finalize(s);
    return v;
  };
  EXPECT_EQ(scalar("PRAGMA journal_mode"), "wal");  // persistent in the file
  EXPECT_EQ(scalar("PRAGMA user_version"), std::to_string(kSchemaVersion));
  sqlite3_close(db);
}

TEST_F(JobStoreTest, NewerSchemaIsRefused) {
  { JobStore store = openStore(); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir_ / std::string(kDatabaseFileName)).c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "PRAGMA user_version = 99", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
  auto s = JobStore::open(dir_);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("newer than this build"), std::string::npos) << s.error().message;
}

TEST_F(JobStoreTest, SecondStoreOnSameDirectoryIsRefused) {
  JobStore store = openStore();
  auto second = JobStore::open(dir_);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.error().code, ErrorCode::kIo);
  EXPECT_NE(second.error().message.find("in use"), std::string::npos);
}

TEST_F(JobStoreTest, SubmitClaimComplete) {
  std::int64_t t = 1000;
  JobStore store = openStore({.clock_ms = [&] { return t; }});
  const JobRecord j = submitOk(store, job("alice", "{\"seed\":1}"));
  EXPECT_EQ(j.id, "j-00000001");
  EXPECT_EQ(j.state, JobState::kPending);
  EXPECT_EQ(j.config_hash, configHash("{\"seed\":1}"));
  EXPECT_EQ(j.created_ms, 1000);
  EXPECT_EQ(j.attempts, 0);

  t = 2000;
  const JobRecord c = claimOk(store);
  EXPECT_EQ(c.id, j.id);
  EXPECT_EQ(c.state, JobState::kRunning);
  EXPECT_EQ(c.attempts, 1);
  EXPECT_EQ(c.started_ms, 2000);
  EXPECT_EQ(c.worker, "w1");
  auto none = store.claimNext();
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());

  t = 3000;
  auto done = store.markCompleted(j.id, "{\"runout\":2.5}", "/srv/runs/j-00000001");
  ASSERT_TRUE(done.ok()) << done.error().describe();
  EXPECT_EQ(done->state, JobState::kCompleted);
  EXPECT_EQ(done->finished_ms, 3000);
  EXPECT_EQ(done->summary_json, "{\"runout\":2.5}");
  EXPECT_EQ(done->result_dir, "/srv/runs/j-00000001");
  EXPECT_FALSE(done->worker.has_value());

  auto got = store.get(j.id, "alice");
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->state, JobState::kCompleted);
  auto counts = store.counts();
  ASSERT_TRUE(counts.ok());
  EXPECT_EQ(counts->of(JobState::kCompleted), 1);
  EXPECT_EQ(counts->total(), 1);
}

TEST_F(JobStoreTest, IdempotentResubmitReturnsSameJob) {
  JobStore store = openStore();
  auto first = store.submit(job("alice", "{\"seed\":1}", "key-1"));
  ASSERT_TRUE(first.ok());
  EXPECT_TRUE(first->created_new);
  ASSERT_TRUE(store.claimNext().ok());  // the original moved on: a retry still gets it back

  auto retry = store.submit(job("alice", "{\"seed\":1}", "key-1"));
  ASSERT_TRUE(retry.ok());
  EXPECT_FALSE(retry->created_new);
  EXPECT_EQ(retry->job.id, first->job.id);
  EXPECT_EQ(retry->job.state, JobState::kRunning);

  // The same key with another config is a client bug, not a silent alias.
  auto other_config = store.submit(job("alice", "{\"seed\":2}", "key-1"));
  ASSERT_FALSE(other_config.ok());
  EXPECT_EQ(other_config.error().path, "/idempotency_key");

  // Keys are per user.
  auto bob = store.submit(job("bob", "{\"seed\":1}", "key-1"));
  ASSERT_TRUE(bob.ok());
  EXPECT_TRUE(bob->created_new);
  EXPECT_NE(bob->job.id, first->job.id);
  EXPECT_EQ(store.counts()->total(), 2);
}

TEST_F(JobStoreTest, UserIsolation) {
  JobStore store = openStore();
  const JobRecord a = submitOk(store, job("alice", "{\"seed\":1}"));
  submitOk(store, job("bob", "{\"seed\":2}"));

  auto foreign = store.get(a.id, "bob");
  ASSERT_FALSE(foreign.ok());
  EXPECT_TRUE(isNotFound(foreign.error()));
  // Another user's job and an absent id look the same (apart from the id asked for).
  auto absent = store.get("j-99999999", "bob");
  ASSERT_FALSE(absent.ok());
  EXPECT_EQ(absent.error().code, foreign.error().code);
  EXPECT_EQ(absent.error().path, foreign.error().path);
  EXPECT_EQ(absent.error().message, "no job j-99999999 for this user");
  EXPECT_EQ(foreign.error().message, "no job " + a.id + " for this user");

  auto bob_list = store.list("bob");
  ASSERT_TRUE(bob_list.ok());
  ASSERT_EQ(bob_list->size(), 1u);
  EXPECT_EQ(bob_list->front().user, "bob");

  auto cancel = store.requestCancel(a.id, "bob");
  ASSERT_FALSE(cancel.ok());
  EXPECT_TRUE(isNotFound(cancel.error()));
  EXPECT_EQ(store.get(a.id, "alice")->state, JobState::kPending);  // untouched
  EXPECT_EQ(store.counts("alice")->total(), 1);
}

TEST_F(JobStoreTest, ClaimIsFifoInSubmissionOrder) {
  // A clock that steps backwards must not let a later submit jump the queue.
  std::int64_t t = 10000;
  JobStore store = openStore({.clock_ms = [&] { return t -= 7; }});
  std::vector<std::string> submitted;
  for (int i = 0; i < 5; ++i) {
    submitted.push_back(
        submitOk(store, job(i % 2 ? "alice" : "bob", "{\"seed\":" + std::to_string(i) + "}")).id);
  }
  std::vector<std::string> claimed;
  for (int i = 0; i < 5; ++i) claimed.push_back(claimOk(store).id);
  EXPECT_EQ(claimed, submitted);
}

TEST_F(JobStoreTest, CancelPendingVsRunning) {
  JobStore store = openStore();
  const JobRecord running = submitOk(store, job("alice", "{\"seed\":1}"));
  const JobRecord pending = submitOk(store, job("alice", "{\"seed\":2}"));
  ASSERT_EQ(claimOk(store).id, running.id);

  auto p = store.requestCancel(pending.id, "alice");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->outcome, CancelOutcome::kCancelled);
  EXPECT_EQ(p->job.state, JobState::kCancelled);
  auto again = store.requestCancel(pending.id, "alice");  // a retried cancel is not an error
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->outcome, CancelOutcome::kCancelled);

  auto r = store.requestCancel(running.id, "alice");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->outcome, CancelOutcome::kRunning);
  EXPECT_EQ(r->job.state, JobState::kRunning);
  EXPECT_TRUE(r->job.cancel_requested_ms.has_value());
  auto m = store.markCancelled(running.id);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->state, JobState::kCancelled);
  EXPECT_TRUE(m->finished_ms.has_value());

  auto claim = store.claimNext();  // nothing left to run
  ASSERT_TRUE(claim.ok());
  EXPECT_FALSE(claim->has_value());
}

TEST_F(JobStoreTest, InvalidTransitionsRefused) {
  JobStore store = openStore();
  const JobRecord j = submitOk(store, job("alice", "{\"seed\":1}"));
  auto early = store.markCompleted(j.id, "{}", "/r");  // PENDING -> COMPLETED
  ASSERT_FALSE(early.ok());
  EXPECT_EQ(early.error().message, "job " + j.id + " is PENDING; it cannot become COMPLETED");

  claimOk(store);
  ASSERT_TRUE(store.markCompleted(j.id, "{}", "/r").ok());
  auto twice = store.markCompleted(j.id, "{}", "/r");
  ASSERT_FALSE(twice.ok());
  EXPECT_EQ(twice.error().message, "job " + j.id + " is COMPLETED; it cannot become COMPLETED");
  auto fail = store.markFailed(j.id, "boom");
  ASSERT_FALSE(fail.ok());
  EXPECT_EQ(fail.error().message, "job " + j.id + " is COMPLETED; it cannot become FAILED");
  auto cancel = store.requestCancel(j.id, "alice");
  ASSERT_FALSE(cancel.ok());
  EXPECT_FALSE(isNotFound(cancel.error()));
  EXPECT_FALSE(store.markCancelled(j.id).ok());
  EXPECT_TRUE(isNotFound(store.markFailed("j-12345678", "x").error()));
  // Recognised by its code, not its words: a message that reads like one is not a not-found error.
  EXPECT_FALSE(isNotFound(Error{ErrorCode::kInvalidArgument, "no job j-1 for this user", "/id"}));
  EXPECT_TRUE(isConflict(cancel.error()));
  EXPECT_FALSE(isConflict(store.markFailed("j-12345678", "x").error()));

  // COMPLETED -> RUNNING: a completed job is never claimed again.
  auto claim = store.claimNext();
  ASSERT_TRUE(claim.ok());
  EXPECT_FALSE(claim->has_value());
  EXPECT_EQ(store.get(j.id, "alice")->state, JobState::kCompleted);
}

TEST_F(JobStoreTest, RestartRequeuesRunningKeepsPending) {
  std::set<std::string> ids;
  {
    JobStore store = openStore();
    for (int i = 0; i < 6; ++i)
      ids.insert(submitOk(store, job("alice", "{\"seed\":" + std::to_string(i) + "}")).id);
    claimOk(store);
    claimOk(store);
    claimOk(store);
    ASSERT_EQ(store.counts()->of(JobState::kRunning), 3);
  }  // closed with 3 RUNNING and 3 PENDING
  JobStore store = openStore();
  auto report = store.recoverAfterRestart();
  ASSERT_TRUE(report.ok()) << report.error().describe();
  EXPECT_EQ(report->requeued, (std::vector<std::string>{"j-00000001", "j-00000002", "j-00000003"}));
  EXPECT_TRUE(report->failed.empty());
  auto all = store.list("alice");
  ASSERT_TRUE(all.ok());
  std::set<std::string> after;
  for (const JobRecord& j : *all) {
    after.insert(j.id);
    EXPECT_EQ(j.state, JobState::kPending) << j.id;
    EXPECT_FALSE(j.worker.has_value());
  }
  EXPECT_EQ(all->size(), 6u);                                // none duplicated
  EXPECT_EQ(after, ids);                                     // none lost
  EXPECT_EQ(store.get("j-00000001", "alice")->attempts, 1);  // attempt counter kept
  // The requeued jobs run again first, in their original order.
  EXPECT_EQ(claimOk(store).id, "j-00000001");
  EXPECT_EQ(claimOk(store).attempts, 2);
}

TEST_F(JobStoreTest, RecoveryFailsAfterMaxAttemptsAndHonoursCancel) {
  for (int restart = 0; restart < 3; ++restart) {
    JobStore store = openStore();
    ASSERT_TRUE(store.recoverAfterRestart().ok());
    if (restart == 0) {
      submitOk(store, job("alice", "{\"seed\":1}"));
      submitOk(store, job("alice", "{\"seed\":2}"));
    }
    EXPECT_EQ(claimOk(store).id, "j-00000001");
    if (restart == 0) {
      EXPECT_EQ(claimOk(store).id, "j-00000002");
      ASSERT_EQ(store.requestCancel("j-00000002", "alice")->outcome, CancelOutcome::kRunning);
    }
  }  // j-1 interrupted three times; j-2's owner cancelled it before the first crash
  JobStore store = openStore();
  auto report = store.recoverAfterRestart();
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(report->failed, std::vector<std::string>{"j-00000001"});
  EXPECT_TRUE(report->requeued.empty());
  auto j1 = store.get("j-00000001", "alice");
  EXPECT_EQ(j1->state, JobState::kFailed);
  EXPECT_EQ(j1->error, "interrupted 3 times");
  EXPECT_EQ(j1->attempts, 3);
  EXPECT_EQ(store.get("j-00000002", "alice")->state, JobState::kCancelled);
}

TEST_F(JobStoreTest, RequeueAttemptWithinTheAttemptLimitThenFails) {
  JobStore store = openStore();  // max_attempts 3
  submitOk(store, job("alice", "{\"seed\":1}"));
  for (int attempt = 1; attempt <= 2; ++attempt) {
    EXPECT_EQ(claimOk(store).attempts, attempt);
    auto back = store.requeueAttempt("j-00000001", "node failed");
    ASSERT_TRUE(back.ok()) << back.error().describe();
    EXPECT_EQ(back->state, JobState::kPending);
    EXPECT_FALSE(back->worker);
  }
  EXPECT_EQ(claimOk(store).attempts, 3);
  auto failed = store.requeueAttempt("j-00000001", "node failed");
  ASSERT_TRUE(failed.ok());
  EXPECT_EQ(failed->state, JobState::kFailed);
  EXPECT_EQ(failed->error, "node failed (attempt 3 of 3, none left)");
  // Not RUNNING any more: a conflict, nothing changes.
  auto again = store.requeueAttempt("j-00000001", "node failed");
  ASSERT_FALSE(again.ok());
  EXPECT_TRUE(isConflict(again.error()));
  // A cancel asked while the attempt was lost ends it CANCELLED, not requeued.
  submitOk(store, job("alice", "{\"seed\":2}"));
  claimOk(store);
  ASSERT_EQ(store.requestCancel("j-00000002", "alice")->outcome, CancelOutcome::kRunning);
  EXPECT_EQ(store.requeueAttempt("j-00000002", "preempted")->state, JobState::kCancelled);
}

TEST_F(JobStoreTest, RecoveryReportsCancelledJobs) {
  {
    JobStore store = openStore();
    submitOk(store, job("alice", "{\"seed\":1}"));
    claimOk(store);
    ASSERT_EQ(store.requestCancel("j-00000001", "alice")->outcome, CancelOutcome::kRunning);
  }
  JobStore store = openStore();
  auto report = store.recoverAfterRestart();
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(report->cancelled, std::vector<std::string>{"j-00000001"});
  EXPECT_TRUE(report->requeued.empty());
}

// The child submits jobs forever and reports each id through a pipe once submit() (its COMMIT) has
// returned; the parent SIGKILLs it after kAcked reports, very likely in the middle of the next commit.
TEST_F(JobStoreTest, CommittedJobsSurviveSigkill) {
  constexpr int kAcked = 40;
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    auto store = JobStore::open(dir_);
    if (!store) ::_exit(2);
    for (int i = 0;; ++i) {
      auto r = store->submit(job("alice", "{\"seed\":" + std::to_string(i) + "}"));
      if (!r) ::_exit(3);
      const std::string line = r->job.id + "\n";
      if (::write(fds[1], line.data(), line.size()) != static_cast<ssize_t>(line.size())) ::_exit(4);
    }
  }
  ::close(fds[1]);
  std::vector<std::string> acked;
  std::string buf;
  char c;
  while (static_cast<int>(acked.size()) < kAcked && ::read(fds[0], &c, 1) == 1) {
    if (c == '\n') {
      acked.push_back(buf);
      buf.clear();
    } else {
      buf += c;
    }
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ::close(fds[0]);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child exited early, status " << status;
  ASSERT_EQ(static_cast<int>(acked.size()), kAcked);

  JobStore store = openStore();  // the lock died with the child
  auto all = store.list("alice", {}, kMaxListLimit);
  ASSERT_TRUE(all.ok());
  std::set<std::string> found;
  for (const JobRecord& j : *all) found.insert(j.id);
  EXPECT_EQ(found.size(), all->size());  // no duplicates
  for (const std::string& id : acked) EXPECT_TRUE(found.count(id)) << "acknowledged job lost: " << id;
  // Ids are dense: whatever committed after the last report is a whole job, never a gap.
  for (std::size_t i = 0; i < all->size(); ++i) {
    char want[32];
    std::snprintf(want, sizeof want, "j-%08zu", i + 1);
    EXPECT_EQ((*all)[i].id, want);
    EXPECT_EQ((*all)[i].config_json, "{\"seed\":" + std::to_string(i) + "}");
  }
  auto next = store.submit(job("alice", "{\"after\":1}"));
  ASSERT_TRUE(next.ok());
  char want[32];
  std::snprintf(want, sizeof want, "j-%08zu", all->size() + 1);
  EXPECT_EQ(next->job.id, want);  // the counter rolled back with any torn transaction
}

TEST_F(JobStoreTest, CacheLookupByHashAndVersion) {
  JobStore store = openStore();
  const std::string cfg = "{\"seed\":7}";
  const JobRecord first = submitOk(store, job("alice", cfg));
  auto miss = store.findCompletedByHash(configHash(cfg), "0.1.0");
  ASSERT_TRUE(miss.ok());
  EXPECT_FALSE(miss->has_value());  // PENDING is no cache entry
  claimOk(store);
  ASSERT_TRUE(store.markCompleted(first.id, "{\"runout\":1}", "/runs/j-00000001").ok());

  auto hit = store.findCompletedByHash(configHash(cfg), "0.1.0");
  ASSERT_TRUE(hit.ok() && hit->has_value());
  EXPECT_EQ((*hit)->id, first.id);
  EXPECT_FALSE(store.findCompletedByHash(configHash(cfg), "0.2.0")->has_value());
  EXPECT_FALSE(store.findCompletedByHash(configHash("{\"seed\":8}"), "0.1.0")->has_value());
  // Same hash but another config (a collision) is not a hit.
  EXPECT_FALSE(
      store.findCompletedByHash(configHash(cfg), "0.1.0", std::string_view("{\"x\":1}"))->has_value());

  // The cache is per user: bob's identical submit runs afresh (it must not reveal that alice ran it).
  JobSubmission bobs = job("bob", cfg);
  bobs.reuse_cached = true;
  auto fresh = store.submit(bobs);
  ASSERT_TRUE(fresh.ok());
  EXPECT_EQ(fresh->job.state, JobState::kPending);
  EXPECT_FALSE(fresh->job.cached_from.has_value());

  JobSubmission again = job("alice", cfg);
  again.reuse_cached = true;
  auto cached = store.submit(again);
  ASSERT_TRUE(cached.ok());
  EXPECT_TRUE(cached->created_new);
  EXPECT_EQ(cached->job.user, "alice");
  EXPECT_EQ(cached->job.state, JobState::kCompleted);
  EXPECT_EQ(cached->job.cached_from, first.id);
  EXPECT_EQ(cached->job.result_dir, "/runs/j-00000001");
  EXPECT_EQ(cached->job.summary_json, "{\"runout\":1}");
  EXPECT_EQ(cached->job.attempts, 0);

  // A forged hash with a different config never serves the other config's result.
  JobSubmission forged = job("mallory", "{\"seed\":666}");
  forged.config_hash = configHash(cfg);
  forged.reuse_cached = true;
  auto f = store.submit(forged);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->job.state, JobState::kPending);
  EXPECT_FALSE(f->job.cached_from.has_value());
}

TEST_F(JobStoreTest, DamagedDatabaseIsRefusedAtOpen) {
  {
    JobStore store = openStore();
    // Enough rows for data pages beyond the schema, then everything into the main file.
    const std::string big(2000, 'x');
    for (int i = 0; i < 40; ++i)
      submitOk(store, job("alice", "{\"pad\":\"" + big + "\",\"i\":" + std::to_string(i) + "}"));
    ASSERT_TRUE(store.checkpoint().ok());
  }
  const fs::path db = dir_ / std::string(kDatabaseFileName);
  const auto size = fs::file_size(db);
  ASSERT_GT(size, 8u * 4096u);
  // Garbage over the middle of the last page: the header page is intact, so only a check finds it.
  {
    std::FILE* f = std::fopen(db.c_str(), "r+b");
    ASSERT_NE(f, nullptr);
    std::fseek(f, static_cast<long>(size - 4096 + 100), SEEK_SET);
    const std::string junk(3000, '\xa5');
    std::fwrite(junk.data(), 1, junk.size(), f);
    std::fclose(f);
  }
  auto s = JobStore::open(dir_);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kIo);
  EXPECT_NE(s.error().message.find("quick_check"), std::string::npos) << s.error().message;
}

TEST_F(JobStoreTest, SweepCreationIsAtomic) {
  JobStore store = openStore();
  SweepSubmission bad;
  bad.user = "alice";
  bad.base_json = "{}";
  bad.grid_json = "{\"mu\":[0.1,0.2,0.3]}";
  bad.configs = {{"{\"mu\":0.1}", "", "0.1.0"}, {"{\"mu\":0.2}", "", "0.1.0"}, {"", "", "0.1.0"}};
  auto failed = store.createSweep(bad);
  ASSERT_FALSE(failed.ok());
  EXPECT_EQ(failed.error().path, "/configs/2/config");
  EXPECT_EQ(store.counts()->total(), 0);  // the first two inserts were rolled back

  SweepSubmission good = bad;
  good.configs[2].config_json = "{\"mu\":0.3}";
  good.idempotency_key = "sweep-key";
  auto sweep = store.createSweep(good);
  ASSERT_TRUE(sweep.ok()) << sweep.error().describe();
  EXPECT_TRUE(sweep->created_new);
  EXPECT_EQ(sweep->sweep.id, "s-00000001");  // the failed sweep's counter bump was rolled back too
  EXPECT_EQ(sweep->sweep.n_jobs, 3);
  ASSERT_EQ(sweep->jobs.size(), 3u);
  EXPECT_EQ(sweep->jobs[0].id, "j-00000001");
  for (const JobRecord& j : sweep->jobs) EXPECT_EQ(j.sweep_id, "s-00000001");

  auto retry = store.createSweep(good);
  ASSERT_TRUE(retry.ok());
  EXPECT_FALSE(retry->created_new);
  EXPECT_EQ(retry->sweep.id, "s-00000001");
  EXPECT_EQ(retry->jobs.size(), 3u);
  EXPECT_EQ(store.counts()->total(), 3);

  submitOk(store, job("alice", "{\"solo\":1}"));
  auto of_sweep = store.list("alice", {.sweep_id = std::string("s-00000001")});
  ASSERT_TRUE(of_sweep.ok());
  EXPECT_EQ(of_sweep->size(), 3u);
  EXPECT_TRUE(store.list("bob", {.sweep_id = std::string("s-00000001")})->empty());
  EXPECT_TRUE(isNotFound(store.getSweep("s-00000001", "bob").error()));
  EXPECT_EQ(store.getSweep("s-00000001", "alice")->grid_json, good.grid_json);

  // Another user may not add jobs to alice's sweep.
  JobSubmission intruder = job("bob", "{\"mu\":0.4}");
  intruder.sweep_id = "s-00000001";
  auto in = store.submit(intruder);
  ASSERT_FALSE(in.ok());
  EXPECT_TRUE(isNotFound(in.error()));
}

TEST_F(JobStoreTest, ListFiltersAndPages) {
  JobStore store = openStore();
  for (int i = 0; i < 5; ++i) submitOk(store, job("alice", "{\"seed\":" + std::to_string(i) + "}"));
  claimOk(store);
  auto pending = store.list("alice", {.state = JobState::kPending});
  ASSERT_TRUE(pending.ok());
  EXPECT_EQ(pending->size(), 4u);
  auto page = store.list("alice", {}, 2, 3);
  ASSERT_TRUE(page.ok());
  ASSERT_EQ(page->size(), 2u);
  EXPECT_EQ((*page)[0].id, "j-00000004");
  EXPECT_EQ((*page)[1].id, "j-00000005");
  EXPECT_EQ(store.list("alice", {}, 0).error().code, ErrorCode::kOutOfRange);
  auto counts = store.counts("alice");
  EXPECT_EQ(counts->of(JobState::kPending), 4);
  EXPECT_EQ(counts->of(JobState::kRunning), 1);
  EXPECT_EQ(store.counts("bob")->total(), 0);
  auto cp = store.checkpoint();
  ASSERT_TRUE(cp.ok()) << cp.error().describe();
  EXPECT_EQ(cp->wal_frames, cp->checkpointed_frames);
}

}  // namespace
// Fair share and paging (docs/server.md, "Quotas and fair share").

TEST_F(JobStoreTest, RoundRobinPrimitivesAndQueuedQuota) {
  JobStore store = openStore();
  for (int i = 0; i < 3; ++i) submitOk(store, job("hog", "{\"seed\":" + std::to_string(i) + "}"));
  const JobRecord bob = submitOk(store, job("bob", "{\"seed\":9}"));
  auto first = store.nextPendingUser("");
  ASSERT_TRUE(first.ok() && first->has_value());
  EXPECT_EQ(**first, "bob");
  auto after_bob = store.nextPendingUser("bob");
  ASSERT_TRUE(after_bob.ok() && after_bob->has_value());
  EXPECT_EQ(**after_bob, "hog");
  auto after_hog = store.nextPendingUser("hog");
  ASSERT_TRUE(after_hog.ok());
  EXPECT_FALSE(after_hog->has_value());
  auto claimed = store.claimNextOf("bob", "w1");
  ASSERT_TRUE(claimed.ok() && claimed->has_value());
  EXPECT_EQ((*claimed)->id, bob.id);
  EXPECT_EQ((*claimed)->state, JobState::kRunning);
  auto none = store.claimNextOf("bob", "w1");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  // The queued quota counts PENDING jobs only and never refuses a seen idempotency key.
  JobSubmission over = job("hog", "{\"seed\":7}", "k7");
  over.max_pending = 3;
  auto refused = store.submit(over);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::kQuotaExceeded);
  over.max_pending = 4;
  ASSERT_TRUE(store.submit(over).ok());
  over.max_pending = 1;
  auto retried = store.submit(over);
  ASSERT_TRUE(retried.ok()) << retried.error().describe();
  EXPECT_FALSE(retried->created_new);
}

TEST_F(JobStoreTest, ListNewestPagesByKey) {
  JobStore store = openStore();
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i)
    ids.push_back(submitOk(store, job("alice", "{\"seed\":" + std::to_string(i) + "}")).id);
  submitOk(store, job("bob", "{\"seed\":1}"));
  ASSERT_EQ(claimOk(store).id, ids[0]);
  auto page = store.listNewest("alice", {}, std::nullopt, std::nullopt, 3);
  ASSERT_TRUE(page.ok());
  ASSERT_EQ(page->size(), 3u);
  EXPECT_EQ((*page)[0].id, ids[6]);
  EXPECT_EQ((*page)[2].id, ids[4]);
  auto next = store.listNewest("alice", {}, std::nullopt, std::stoll(ids[4].substr(2)), 10);
  ASSERT_TRUE(next.ok());
  ASSERT_EQ(next->size(), 4u);
  EXPECT_EQ(next->back().id, ids[0]);
  auto running =
      store.listNewest("alice", {JobState::kRunning, JobState::kCompleted}, std::nullopt, std::nullopt, 10);
  ASSERT_TRUE(running.ok());
  ASSERT_EQ(running->size(), 1u);
  EXPECT_EQ(running->front().id, ids[0]);
  auto used = store.usedWallMs("alice");
  ASSERT_TRUE(used.ok());
  EXPECT_GE(*used, 0);
}

}  // namespace runout::store
