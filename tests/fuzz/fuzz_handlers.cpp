// libFuzzer harness: runoutd's request handlers (server/runoutd handlers.h, RequestHandler) against a
// real JobStore, a SQLite file in a temporary folder (on /dev/shm where it exists: the store fsyncs every
// change, and on tmpfs that costs nothing).
//
// One JobStore serves every input: an input that may have written to it is undone before the next one
// by copying the fixture's pages back into the live database with SQLite's online backup API (a raw
// connection beside the store's, see World::reset). Reopening the store per input instead (copy the
// file, JobStore::open with its quick_check, schema load and index checks, close) took about 45 % of the
// harness's time under ASan and ran a few inputs per CPU millisecond at best; an in-memory database was
// rejected because JobStore opens a file in a data directory (its lock, WAL mode, permissions), which is
// the code the fuzzer should exercise. JobStore::open itself still runs at every "!restart".
//
// An input is a session: lines separated by '\n', run in order against one store.
//   a line with kFrameSeparator    the raw frames of one message (the fuzzer supplies the signature)
//   any other line                 the JSON body of one request, after the "RUNOUT01" frame
//   "!claim", "!complete", "!fail" what the scheduler and a worker do: claim the oldest PENDING job and
//                                  leave it RUNNING, mark it COMPLETED (with the fixture's files), FAILED
//   "!stopped"                     what the transport does once the workers named in the last reply's
//                                  stop_jobs have exited: markCancelled
//   "!restart"                     a server restart: the store is reopened, recoverAfterRestart, a new
//                                  JobBook
// Every input starts from the same fixture store (users alice and bob, jobs j-00000001.. in every state,
// a completed job with files, a sweep; see makeFixture), so an input found to crash replays alone.
//
// Invariants checked on every reply, beyond "no crash, no sanitizer report":
//   - the reply encodes to a signature and a body frame, with the request's request_id;
//   - no error is `internal` (a bug by definition; the store is on a healthy file system);
//   - every job status record in a reply belongs to the requesting user (no other user's job leaks);
//   - effects: a watch is registered only on an ok reply for a non-terminal job of the requester, and
//     stop_jobs names only RUNNING jobs of the requester whose cancel is recorded.
#include <sqlite3.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <variant>
#include <vector>

#include "fuzz_support.h"
#include "proto/envelope.h"
#include "proto/messages.h"
#include "server/runoutd/handlers.h"
#include "server/store/job_store.h"

namespace {

namespace fs = std::filesystem;
namespace proto = runout::proto;
namespace store = runout::store;
namespace runoutd = runout::runoutd;
using runout::ErrorCode;
using runout::fuzz::fail;

/// Most lines of one input that are run: bounds the time of one input (a sweep line may create jobs).
constexpr std::size_t kMaxLines = 32;
/// The handlers' sweep limit here: small, so that a sweep line stays fast (the limit logic is the same
/// at 1000; only the time per point differs).
constexpr std::uint64_t kFuzzMaxSweepPoints = 16;

const char* kTinySphere =
    R"({"grain_model":"sphere","d_m":0.002,"R_i_over_d":2,"alpha":1,"t_max_s":0.02,"seed":1})";

/// Folder for the stores: tmpfs where it exists (see the header).
fs::path scratchRoot() {
  std::error_code ec;
  if (fs::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0) return "/dev/shm";
  return fs::temp_directory_path();
}

fs::path makeTempDir() {
  std::string pattern = (scratchRoot() / "runout-fuzz-handlers-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) fail("mkdtemp failed", pattern);
  return pattern;
}

std::string configJson(std::uint64_t seed) {
  auto config = proto::decodeColumnConfig(kTinySphere);
  if (!config) fail("fixture config refused", config.error().describe());
  config->seed = seed;
  return proto::encodeColumnConfig(*config);
}

template <class T>
T must(runout::Result<T> result, std::string_view what) {
  if (!result) fail(what, result.error().describe());
  return std::move(*result);
}

/// The process-wide state: the fixture (made once, copied for every input) and the live store.
struct World {
  fs::path root;          ///< everything of this process
  fs::path template_dir;  ///< the fixture store, closed
  fs::path results_dir;   ///< the fixture's result files (a completed job's folder)
  fs::path live_dir;      ///< the store of the current input
  std::optional<store::JobStore> store;
  std::optional<runoutd::JobBook> book;
  std::optional<runoutd::RequestHandler> handler;
  sqlite3* fixture_db = nullptr;       ///< the template database, read-only: the pages a reset copies
  sqlite3* live_db = nullptr;          ///< a second connection to the live database, the backup's target
  std::vector<std::string> stop_jobs;  ///< the last reply's stop_jobs, for "!stopped"
  /// Whether the live store may differ from the fixture: the next input then starts from a fresh copy.
  /// Copying and opening a store costs milliseconds, far more than most inputs, so inputs that only read
  /// (decode errors, status, list, result, fetch, ...) share one copy; they cannot change what the next
  /// input sees.
  bool dirty = true;

  ~World() {
    handler.reset();
    store.reset();
    sqlite3_close_v2(live_db);
    sqlite3_close_v2(fixture_db);
    std::error_code ec;
    fs::remove_all(root, ec);
  }

  runoutd::HandlerConfig handlerConfig() const {
    runoutd::HandlerConfig config;
    config.server_version = "runoutd fuzz";
    config.engine_version = "fuzz-engine";
    config.data_dir = live_dir.string();
    config.limits.max_sweep_points = kFuzzMaxSweepPoints;
    return config;
  }

  void openLive() {
    store.emplace(must(store::JobStore::open(live_dir), "open the store"));
    book.emplace();
    handler.emplace(*store, *book, handlerConfig());
  }

  void closeLive() {
    handler.reset();
    book.reset();
    store.reset();
  }

  /// Submits one job of `user` the way the handler does (canonical config, this engine version).
  store::JobRecord submit(store::JobStore& s, const std::string& user, std::uint64_t seed) {
    store::JobSubmission sub;
    sub.user = user;
    sub.config_json = configJson(seed);
    sub.engine_version = "fuzz-engine";
    sub.idempotency_key = "fixture-" + std::to_string(seed);
    return must(s.submit(sub), "fixture submit").job;
  }

  /// The fixture: alice's j-00000001 COMPLETED (with files), j-00000002 FAILED, j-00000003 RUNNING,
  /// j-00000004 CANCELLED, j-00000005 PENDING; bob's j-00000006 PENDING and j-00000007 COMPLETED; alice's
  /// sweep s-00000001 with j-00000008 and j-00000009 PENDING.
  void makeFixture() {
    fs::create_directories(results_dir);
    std::ofstream(results_dir / "summary.json") << R"({"status":"at_rest","runout":1.5,"R_inf_m":0.006})";
    std::ofstream(results_dir / "config.json") << configJson(1);
    {
      std::ofstream csv(results_dir / "grains.csv");
      csv << "id,x_m,y_m,z_m\n";
      for (int i = 0; i < 200; ++i) csv << i << ",0.001,0.002," << 0.001 * i << "\n";
    }
    std::ofstream(results_dir / ".hidden") << "not served";
    std::ofstream(results_dir / "partial.tmp.h5") << "a writer's temporary";
    fs::create_directories(results_dir / "folder");

    auto s = must(store::JobStore::open(template_dir), "open the fixture store");
    const std::string summary = R"({"status":"at_rest","runout":1.5})";
    submit(s, "alice", 1);
    auto j1 = must(s.claimNext("w1"), "claim 1");
    must(s.markCompleted(j1->id, summary, results_dir.string()), "complete 1");
    submit(s, "alice", 2);
    auto j2 = must(s.claimNext("w2"), "claim 2");
    must(s.markFailed(j2->id, "numerical: grain 3 overlap at step 17"), "fail 2");
    submit(s, "alice", 3);
    must(s.claimNext("w3"), "claim 3");
    auto j4 = submit(s, "alice", 4);
    must(s.requestCancel(j4.id, "alice"), "cancel 4");
    submit(s, "alice", 5);
    submit(s, "bob", 6);
    submit(s, "bob", 7);
    // Bob's j-00000007 completes: claim j-5 and j-6 first, then put them back (a restart requeues them).
    must(s.claimNext("w5"), "claim 5");
    must(s.claimNext("w6"), "claim 6");
    auto j7 = must(s.claimNext("w7"), "claim 7");
    must(s.markCompleted(j7->id, summary, results_dir.string()), "complete 7");
    must(s.recoverAfterRestart(), "requeue 3, 5, 6");
    must(s.claimNext("w3"), "claim 3 again");
    store::SweepSubmission sweep;
    sweep.user = "alice";
    sweep.base_json = R"({"grain_model":"sphere","d_m":0.002,"alpha":1,"t_max_s":0.02})";
    sweep.grid_json = R"({"R_i_over_d":[2,3]})";
    sweep.configs = {{configJson(8), "", "fuzz-engine"}, {configJson(9), "", "fuzz-engine"}};
    sweep.idempotency_key = "fixture-sweep";
    must(s.createSweep(sweep), "fixture sweep");
    must(s.checkpoint(), "checkpoint the fixture");
  }

  /// The live store back to the fixture: the fixture's pages copied over the live database by the
  /// store's own rules (a write transaction on the live file, in WAL mode, with the store's connection
  /// idle between inputs, so it sees the new content at its next read like any other writer's). The
  /// JobBook and the handler are made anew, as a fresh server would.
  void reset() {
    handler.reset();
    book.reset();
    sqlite3_backup* backup = sqlite3_backup_init(live_db, "main", fixture_db, "main");
    if (backup == nullptr) fail("sqlite3_backup_init", sqlite3_errmsg(live_db));
    const int step = sqlite3_backup_step(backup, -1);
    const int done = sqlite3_backup_finish(backup);
    if (step != SQLITE_DONE || done != SQLITE_OK)
      fail("restoring the fixture failed", sqlite3_errmsg(live_db));
    stop_jobs.clear();
    book.emplace();
    handler.emplace(*store, *book, handlerConfig());
    dirty = false;
  }

  /// The live store, once per process: a copy of the fixture opened by JobStore::open, and the two
  /// connections reset() copies with.
  void makeLive() {
    fs::create_directories(live_dir);
    const auto db = std::string(store::kDatabaseFileName);
    fs::copy_file(template_dir / db, live_dir / db);
    openLive();
    // Read-write only so that SQLite may open the WAL files beside it; nothing writes to it.
    if (sqlite3_open_v2((template_dir / db).c_str(), &fixture_db, SQLITE_OPEN_READWRITE, nullptr) !=
        SQLITE_OK)
      fail("open the fixture database", sqlite3_errmsg(fixture_db));
    if (sqlite3_open_v2((live_dir / db).c_str(), &live_db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK)
      fail("open the live database", sqlite3_errmsg(live_db));
    sqlite3_busy_timeout(live_db, 5000);
  }

  World() : root(makeTempDir()) {
    template_dir = root / "template";
    results_dir = root / "results";
    live_dir = root / "live";
    makeFixture();
    makeLive();
  }
};

World& world() {
  static World w;
  return w;
}

/// The job status records a reply carries.
std::vector<const proto::JobStatus*> jobsOf(const proto::Reply& reply) {
  std::vector<const proto::JobStatus*> jobs;
  std::visit(
      [&](const auto& body) {
        using T = std::decay_t<decltype(body)>;
        if constexpr (std::is_same_v<T, proto::SubmitReply> || std::is_same_v<T, proto::StatusReply> ||
                      std::is_same_v<T, proto::WatchReply>) {
          jobs.push_back(&body.job);
        } else if constexpr (std::is_same_v<T, proto::ListReply> || std::is_same_v<T, proto::CancelReply>) {
          for (const auto& j : body.jobs) jobs.push_back(&j);
        }
      },
      reply.body);
  return jobs;
}

void checkOutcome(World& w, const proto::Frames& frames, const runout::Result<proto::Request>& request,
                  const runoutd::HandlerOutcome& out) {
  const proto::Reply& reply = out.reply;
  const std::string body_text = frames.size() > 1 ? frames[1].substr(0, 2000) : std::string();

  // What the transport sends. Decoding it again is fuzz_request_decoder's work (it fuzzes the reply
  // decoder) and would double the time per input here.
  const proto::Frames sent = proto::encodeReplyFrames(reply);
  if (sent.size() < 2 || sent[0] != proto::kProtocolSignature)
    fail("a reply without signature and body", body_text);
  if (request && reply.request_id != request->request_id) fail("reply request_id differs", body_text);
  if (const auto* error = std::get_if<runout::Error>(&reply.body)) {
    if (error->code == ErrorCode::kInternal) fail("internal error", error->describe() + "\n  " + body_text);
    if (!request) return;
    // A decoded request may still be refused; its error must name the place.
    if (error->message.empty()) fail("error without a message", body_text);
  }
  if (!request) {
    if (reply.ok()) fail("an undecodable request got an ok reply", body_text);
    return;
  }
  const std::string& user = request->user;
  for (const proto::JobStatus* job : jobsOf(reply)) {
    if (job->user != user)
      fail("a reply shows another user's job", job->job_id + " of " + job->user + " to " + user);
  }
  if (out.effects.watch_job) {
    if (!reply.ok()) fail("a watch registered with an error reply", body_text);
    auto job = w.store->get(*out.effects.watch_job, user);
    if (!job) fail("a watch registered on a job the requester does not own", *out.effects.watch_job);
    if (store::isTerminal(job->state)) fail("a watch registered on a terminal job", job->id);
  }
  for (const std::string& id : out.effects.stop_jobs) {
    auto job = w.store->get(id, user);
    if (!job) fail("stop_jobs names a job the requester does not own", id);
    if (job->state != store::JobState::kRunning || !job->cancel_requested_ms) {
      fail("stop_jobs names a job that is not RUNNING with a recorded cancel", id);
    }
  }
}

/// Whether a request of this type may write to the store (the others only read it, and the JobBook
/// entries they create are derived from the records, so the next input sees the fixture unchanged).
bool isMutating(proto::RequestType type) {
  return type == proto::RequestType::kSubmit || type == proto::RequestType::kSweep ||
         type == proto::RequestType::kCancel;
}

void runCommand(World& w, std::string_view line) {
  w.dirty = true;
  if (line == "!claim" || line == "!complete" || line == "!fail") {
    auto claimed = w.store->claimNext("fuzz-worker");
    if (!claimed) fail("claimNext failed", claimed.error().describe());
    if (!*claimed) return;
    w.book->bump(**claimed);
    if (line == "!complete") {
      auto done = w.store->markCompleted((*claimed)->id, R"({"status":"at_rest","runout":1.25})",
                                         w.results_dir.string());
      if (!done) fail("markCompleted failed", done.error().describe());
    } else if (line == "!fail") {
      auto failed = w.store->markFailed((*claimed)->id, "fuzz: worker failed");
      if (!failed) fail("markFailed failed", failed.error().describe());
    }
  } else if (line == "!stopped") {
    for (const std::string& id : w.stop_jobs) {
      auto cancelled = w.store->markCancelled(id);
      // A job may have left RUNNING since (completed by "!complete"): then the store refuses, as it should.
      if (!cancelled && cancelled.error().code == ErrorCode::kInternal) fail("markCancelled", id);
    }
    w.stop_jobs.clear();
  } else if (line == "!restart") {
    w.closeLive();
    w.openLive();
    if (auto report = w.store->recoverAfterRestart(); !report)
      fail("recoverAfterRestart", report.error().describe());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  World& w = world();
  if (w.dirty) w.reset();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  for (std::size_t n = 0; n < kMaxLines && start <= input.size(); ++n) {
    std::size_t end = input.find('\n', start);
    if (end == std::string_view::npos) end = input.size();
    const std::string_view line = input.substr(start, end - start);
    start = end + 1;
    if (!line.empty() && line[0] == '!') {
      runCommand(w, line);
      continue;
    }
    proto::Frames frames;
    if (line.find(runout::fuzz::kFrameSeparator) != std::string_view::npos) {
      frames = runout::fuzz::splitFrames(reinterpret_cast<const std::uint8_t*>(line.data()), line.size());
    } else {
      frames = {std::string(proto::kProtocolSignature), std::string(line)};
    }
    // Decoded once here for the checks; a request that decodes goes to handle(), what handleFrames does
    // after the same decode, and one that does not goes through handleFrames' error path.
    auto request = proto::decodeRequestFrames(frames, w.handler->config().limits.max_message_bytes);
    if (request && isMutating(request->type())) w.dirty = true;
    const runoutd::HandlerOutcome out =
        request ? w.handler->handle(*request) : w.handler->handleFrames(frames);
    checkOutcome(w, frames, request, out);
    if (!out.effects.stop_jobs.empty()) w.stop_jobs = out.effects.stop_jobs;
  }
  return 0;
}
