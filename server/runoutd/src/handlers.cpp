#include "server/runoutd/handlers.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <utility>

#include "safe_open.h"

namespace runout::runoutd {

namespace fs = std::filesystem;
using proto::Reply;

namespace {

proto::UnixMillis nowMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

HandlerOutcome ok(const proto::Request& r, proto::ReplyBody body) {
  return HandlerOutcome{Reply{r.request_id, std::move(body)}, {}};
}

HandlerOutcome fail(const std::string& request_id, ErrorCode code, std::string message, std::string path) {
  return HandlerOutcome{proto::errorReply(request_id, Error{code, std::move(message), std::move(path)}), {}};
}

HandlerOutcome failStore(const std::string& request_id, Error error, const std::string& path) {
  return HandlerOutcome{storeErrorReply(request_id, std::move(error), path), {}};
}

/// A file name the protocol allows (PROTOCOL.md "file name"): no folders, no leading dot or dash.
bool isFetchableName(const std::string& name) {
  if (name.empty() || name.size() > 128 || name[0] == '.' || name[0] == '-') return false;
  if (name.find(".tmp.") != std::string::npos) return false;  // a writer's temporary, not a result
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' ||
           c == '_' || c == '-';
  });
}

/// Every result file of a job folder, by name.
std::vector<proto::FileInfo> listFiles(const std::string& dir) {
  std::vector<proto::FileInfo> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!isFetchableName(name) || !isServedFile(entry.path())) continue;
    files.push_back({name, static_cast<std::uint64_t>(entry.file_size(ec))});
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return files;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// JobBook

std::uint64_t JobBook::seq(const store::JobRecord& job) {
  auto it = seq_.find(job.id);
  if (it == seq_.end()) {
    // 1 at creation, one more per claim (PENDING -> RUNNING), one more on reaching a terminal state: the
    // value the job would have had without progress events.
    const std::uint64_t start =
        1 + static_cast<std::uint64_t>(job.attempts) + (store::isTerminal(job.state) ? 1 : 0);
    it = seq_.emplace(job.id, SeqEntry{start, false}).first;
  }
  if (store::isTerminal(job.state) && !it->second.terminal) {
    it->second.terminal = true;
    terminal_order_.push_back(job.id);
    // The job just listed is the newest, never the one evicted (kTerminalKept >= 1), so `it` stays valid.
    while (terminal_order_.size() > kTerminalKept) {
      seq_.erase(terminal_order_.front());
      progress_.erase(terminal_order_.front());
      terminal_order_.pop_front();
    }
  }
  return it->second.seq;
}

std::uint64_t JobBook::bump(const store::JobRecord& job) {
  seq(job);
  return ++seq_[job.id].seq;
}

proto::Progress JobBook::progress(const store::JobRecord& job) const {
  proto::Progress p;
  if (job.state == store::JobState::kCompleted) {
    p.fraction = 1.0;
    p.eta_s = 0.0;
  }
  if (auto it = progress_.find(job.id); it != progress_.end()) {
    p = it->second;
    if (job.state == store::JobState::kCompleted) p.fraction = 1.0;
  }
  return p;
}

void JobBook::setProgress(const std::string& job_id, const proto::Progress& progress) {
  progress_[job_id] = progress;
}

void JobBook::clearProgress(const std::string& job_id) { progress_.erase(job_id); }

void JobBook::setQueued(const std::string& job_id, bool queued) {
  if (queued) {
    queued_.insert(job_id);
  } else {
    queued_.erase(job_id);
  }
}

proto::JobStatus toJobStatus(const store::JobRecord& job, JobBook& book) {
  proto::JobStatus s;
  s.job_id = job.id;
  s.user = job.user;
  // Claimed, but still in the backend's queue (Slurm PENDING): the user sees PENDING.
  s.state =
      job.state == store::JobState::kRunning && book.queued(job.id) ? store::JobState::kPending : job.state;
  s.sweep_id = job.sweep_id;
  s.created_at_ms = job.created_ms;
  s.started_at_ms = job.started_ms;
  s.finished_at_ms = job.finished_ms;
  s.attempts = job.attempts;
  s.seq = book.seq(job);
  s.progress = book.progress(job);
  s.error = job.error;
  return s;
}

proto::Reply storeErrorReply(const std::string& request_id, Error error, const std::string& path) {
  if (store::isNotFound(error)) {
    error.path = path;
  } else if (error.path != "/idempotency_key") {
    error.path = "";
  }
  return proto::errorReply(request_id, std::move(error));
}

// ---------------------------------------------------------------------------------------------------
// RequestHandler

RequestHandler::RequestHandler(store::JobStore& store, JobBook& book, HandlerConfig config)
    : store_(store), book_(book), config_(std::move(config)) {}

HandlerOutcome RequestHandler::handleFrames(const proto::Frames& frames, std::size_t reply_room_bytes) {
  auto request = proto::decodeRequestFrames(frames, config_.limits.max_message_bytes);
  if (!request) {
    // The request id is worth finding for the error reply when the body itself parsed.
    std::string request_id;
    if (auto envelope = proto::decodeEnvelope(frames, config_.limits.max_message_bytes)) {
      request_id = proto::peekRequestId(envelope->body);
    }
    return HandlerOutcome{proto::errorReply(request_id, request.error()), {}};
  }
  return handle(*request, reply_room_bytes);
}

HandlerOutcome RequestHandler::handle(const proto::Request& r, std::size_t reply_room_bytes) {
  return std::visit(
      [&](const auto& body) -> HandlerOutcome {
        using T = std::decay_t<decltype(body)>;
        if constexpr (std::is_same_v<T, proto::HelloRequest>) return hello(r, body);
        if constexpr (std::is_same_v<T, proto::SubmitRequest>) return submit(r, body);
        if constexpr (std::is_same_v<T, proto::SweepRequest>) return sweep(r, body);
        if constexpr (std::is_same_v<T, proto::StatusRequest>) return status(r, body);
        if constexpr (std::is_same_v<T, proto::ListRequest>) return list(r, body);
        if constexpr (std::is_same_v<T, proto::WatchRequest>) return watch(r, body);
        if constexpr (std::is_same_v<T, proto::CancelRequest>) return cancel(r, body);
        if constexpr (std::is_same_v<T, proto::ResultRequest>) return result(r, body);
        if constexpr (std::is_same_v<T, proto::FetchRequest>) return fetch(r, body, reply_room_bytes);
        if constexpr (std::is_same_v<T, proto::PingRequest>) return ok(r, proto::PingReply{nowMs()});
      },
      r.body);
}

Result<store::JobRecord> RequestHandler::ownJob(const std::string& job_id, const std::string& user) {
  return store_.get(job_id, user);
}

HandlerOutcome RequestHandler::hello(const proto::Request& r, const proto::HelloRequest& b) {
  if (b.protocol_version != proto::kProtocolVersion) {
    return fail(r.request_id, ErrorCode::kVersionMismatch,
                "this server speaks protocol version 1, not " + std::to_string(b.protocol_version),
                "/protocol_version");
  }
  proto::HelloReply reply;
  reply.server_version = config_.server_version;
  reply.user = r.user;
  reply.limits = config_.limits;
  return ok(r, reply);
}

HandlerOutcome RequestHandler::submit(const proto::Request& r, const proto::SubmitRequest& b) {
  store::JobSubmission s;
  s.user = r.user;
  s.config_json = proto::encodeColumnConfig(b.config);
  s.engine_version = config_.engine_version;
  s.idempotency_key = b.idempotency_key;
  s.reuse_cached = true;
  s.max_pending = config_.quotas.maxPending(r.user);
  if (auto q = config_.quotas.checkCoreHours(store_, r.user); !q)
    return failStore(r.request_id, q.error(), "");
  auto outcome = store_.submit(s);
  if (!outcome) return failStore(r.request_id, outcome.error(), "");
  proto::SubmitReply reply;
  reply.job = toJobStatus(outcome->job, book_);
  reply.duplicate = !outcome->created_new;
  HandlerOutcome out = ok(r, reply);
  out.effects.schedule = outcome->job.state == store::JobState::kPending;
  return out;
}

HandlerOutcome RequestHandler::sweep(const proto::Request& r, const proto::SweepRequest& b) {
  auto points = proto::expandSweep(b.base, b.grid, config_.limits.max_sweep_points);
  if (!points) return HandlerOutcome{proto::errorReply(r.request_id, points.error()), {}};
  store::SweepSubmission s;
  s.user = r.user;
  s.base_json = b.base.dump();
  nlohmann::json grid = nlohmann::json::object();
  for (const auto& [key, values] : b.grid) grid[key] = values;
  s.grid_json = grid.dump();
  s.idempotency_key = b.idempotency_key;
  s.reuse_cached = true;
  s.max_pending = config_.quotas.maxPending(r.user);
  if (auto q = config_.quotas.checkCoreHours(store_, r.user); !q)
    return failStore(r.request_id, q.error(), "");
  for (const auto& point : *points) {
    s.configs.push_back({proto::encodeColumnConfig(point.config), "", config_.engine_version});
  }
  auto outcome = store_.createSweep(s);
  if (!outcome) return failStore(r.request_id, outcome.error(), "");
  proto::SweepReply reply;
  reply.sweep_id = outcome->sweep.id;
  reply.duplicate = !outcome->created_new;
  for (std::size_t i = 0; i < outcome->jobs.size(); ++i) {
    reply.jobs.push_back(
        {outcome->jobs[i].id, i < points->size() ? (*points)[i].point : nlohmann::json(nullptr)});
  }
  HandlerOutcome out = ok(r, reply);
  out.effects.schedule = true;
  return out;
}

HandlerOutcome RequestHandler::status(const proto::Request& r, const proto::StatusRequest& b) {
  auto job = ownJob(b.job_id, r.user);
  if (!job) return failStore(r.request_id, job.error(), "/job_id");
  return ok(r, proto::StatusReply{toJobStatus(*job, book_)});
}

HandlerOutcome RequestHandler::list(const proto::Request& r, const proto::ListRequest& b) {
  const std::string owner = b.owner.value_or(r.user);
  if (owner != r.user && !config_.quotas.isAdmin(r.user)) {
    return fail(r.request_id, ErrorCode::kForbidden, "only an admin may list another user's jobs", "/owner");
  }
  if (b.limit > config_.limits.max_list_limit) {
    return fail(r.request_id, ErrorCode::kOutOfRange,
                std::to_string(b.limit) + " is out of range; allowed [1, " +
                    std::to_string(config_.limits.max_list_limit) + "]",
                "/limit");
  }
  // Keyset paging (docs/server.md): the cursor is "c" + the seq of the last job of the previous page,
  // and the next page is the jobs below it, newest first, read from the (user, seq) index. So a page
  // costs its own rows whatever the history, and jobs submitted meanwhile never shift a page.
  std::optional<std::int64_t> before;
  if (b.cursor) {
    const std::string& c = *b.cursor;
    if (c.size() < 2 || c.size() > 19 || c[0] != 'c' || !std::all_of(c.begin() + 1, c.end(), ::isdigit)) {
      return fail(r.request_id, ErrorCode::kInvalidArgument, "not a cursor of this server: " + c, "/cursor");
    }
    before = std::stoll(c.substr(1));
  }
  const std::vector<store::JobState>& states = b.states;  // one enum: proto::JobState
  // One row more than the page tells whether there is a next page without a count.
  auto page = store_.listNewest(owner, states, b.sweep_id, before, static_cast<int>(b.limit) + 1);
  if (!page) return failStore(r.request_id, page.error(), "");
  proto::ListReply reply;
  const std::size_t n = std::min(page->size(), static_cast<std::size_t>(b.limit));
  for (std::size_t i = 0; i < n; ++i) reply.jobs.push_back(toJobStatus((*page)[i], book_));
  if (page->size() > n) {
    const std::string& last = (*page)[n - 1].id;  // "j-" + seq
    reply.next_cursor = "c" + std::to_string(std::stoll(last.substr(2)));
  }
  return ok(r, reply);
}

HandlerOutcome RequestHandler::watch(const proto::Request& r, const proto::WatchRequest& b) {
  auto job = ownJob(b.job_id, r.user);
  if (!job) return failStore(r.request_id, job.error(), "/job_id");
  HandlerOutcome out = ok(r, proto::WatchReply{toJobStatus(*job, book_)});
  if (!store::isTerminal(job->state)) {
    out.effects.watch_job = job->id;
    out.effects.watch_user = r.user;
  }
  return out;
}

HandlerOutcome RequestHandler::cancel(const proto::Request& r, const proto::CancelRequest& b) {
  std::vector<std::string> ids;
  if (b.job_id) {
    ids.push_back(*b.job_id);
  } else if (b.sweep_id) {
    auto sweep = store_.getSweep(*b.sweep_id, r.user);
    if (!sweep) return failStore(r.request_id, sweep.error(), "/sweep_id");
    store::JobFilter filter;
    filter.sweep_id = *b.sweep_id;
    auto jobs = store_.list(r.user, filter, store::kMaxListLimit, 0);
    if (!jobs) return failStore(r.request_id, jobs.error(), "");
    for (const auto& j : *jobs) ids.push_back(j.id);
  } else {
    return fail(r.request_id, ErrorCode::kMissingField, "give job_id or sweep_id", "/job_id");
  }
  Effects effects;
  proto::CancelReply reply;
  for (const auto& id : ids) {
    auto before = ownJob(id, r.user);
    if (!before) return failStore(r.request_id, before.error(), "/job_id");
    if (b.sweep_id && store::isTerminal(before->state)) {
      reply.jobs.push_back(toJobStatus(*before, book_));
      continue;
    }
    auto result = store_.requestCancel(id, r.user);
    if (!result) return failStore(r.request_id, result.error(), "/job_id");
    if (result->outcome == store::CancelOutcome::kRunning) {
      effects.stop_jobs.push_back(id);
    } else if (before->state != store::JobState::kCancelled) {
      book_.bump(result->job);
      effects.changed.push_back(result->job);
    }
    reply.jobs.push_back(toJobStatus(result->job, book_));
  }
  HandlerOutcome out = ok(r, reply);
  out.effects = std::move(effects);
  return out;
}

HandlerOutcome RequestHandler::result(const proto::Request& r, const proto::ResultRequest& b) {
  auto job = ownJob(b.job_id, r.user);
  if (!job) return failStore(r.request_id, job.error(), "/job_id");
  if (job->state != store::JobState::kCompleted || !job->result_dir) {
    return fail(r.request_id, ErrorCode::kConflict,
                "job " + job->id + " is " + std::string(store::jobStateName(job->state)) + ", not COMPLETED",
                "/job_id");
  }
  proto::ResultReply reply;
  reply.job_id = job->id;
  if (job->summary_json) {
    reply.summary = nlohmann::json::parse(*job->summary_json, nullptr, false);
    if (!reply.summary.is_object()) reply.summary = nlohmann::json::object();
  }
  reply.files = listFiles(*job->result_dir);
  return ok(r, reply);
}

HandlerOutcome RequestHandler::fetch(const proto::Request& r, const proto::FetchRequest& b,
                                     std::size_t reply_room_bytes) {
  auto job = ownJob(b.job_id, r.user);
  if (!job) return failStore(r.request_id, job.error(), "/job_id");
  if (job->state != store::JobState::kCompleted || !job->result_dir) {
    return fail(r.request_id, ErrorCode::kConflict,
                "job " + job->id + " is " + std::string(store::jobStateName(job->state)) + ", not COMPLETED",
                "/job_id");
  }
  if (b.max_bytes > config_.limits.max_chunk_bytes) {
    return fail(r.request_id, ErrorCode::kOutOfRange,
                std::to_string(b.max_bytes) + " is out of range; allowed [1, " +
                    std::to_string(config_.limits.max_chunk_bytes) + "]",
                "/max_bytes");
  }
  const fs::path path = fs::path(*job->result_dir) / b.file;
  // O_NOFOLLOW and only regular files of ours (safe_open.h): a planted symlink is "no file".
  auto file = isFetchableName(b.file) ? openResultFile(path) : Result<ResultFile>(Error{});
  if (!file) {
    return fail(r.request_id, ErrorCode::kNotFound, "job " + job->id + " has no file " + b.file, "/file");
  }
  const std::uint64_t total = file->size();
  if (b.offset > total) {
    return fail(
        r.request_id, ErrorCode::kOutOfRange,
        std::to_string(b.offset) + " is past the end of " + b.file + " (" + std::to_string(total) + " bytes)",
        "/offset");
  }
  const std::uint64_t size = std::min<std::uint64_t>(b.max_bytes, total - b.offset);
  // Credit-based flow (PROTOCOL.md 5.9): a client that has not read the chunks it asked for gets no more
  // until it does; the file is not even read. 4 KiB covers the JSON frame of the reply.
  if (size + 4096 > reply_room_bytes) {
    return fail(r.request_id, ErrorCode::kUnavailable,
                "this connection has " + std::to_string(reply_room_bytes) +
                    " bytes of reply credit left (--max-peer-queued-bytes) and this chunk needs " +
                    std::to_string(size) + ": read the replies already sent before asking for more",
                "");
  }
  proto::FetchReply reply;
  reply.job_id = job->id;
  reply.file = b.file;
  reply.offset = b.offset;
  reply.total_bytes = total;
  if (auto read = file->readAt(b.offset, size, reply.chunk); !read) {
    return fail(r.request_id, ErrorCode::kIo, "cannot read " + b.file + ": " + read.error().message, "");
  }
  reply.eof = b.offset + size == total;
  return ok(r, reply);
}

}  // namespace runout::runoutd
