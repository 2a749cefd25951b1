// `runout watch`: follows one job to a terminal state over the watch stream (PROTOCOL.md 5.6, the zguide's
// Clone pattern). The watch reply is a snapshot with the job's seq; events with seq <= the last one held
// are repeats and dropped; an event more than one past it means events were lost, and a quiet stream
// (nothing for --timeout-ms) may mean a dead connection: both are answered with a status request on the
// same socket, whose snapshot replaces what we hold. A watch or status without a reply counts as a failed
// attempt; after 1 + --retries of them in a row the watch gives up (exit 3). Each retry opens a new socket
// and sends a new watch (Lazy Pirate).
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "client/commands.h"
#include "client/progress_bar.h"

namespace runout::client {

namespace {

using Clock = std::chrono::steady_clock;

bool stderrIsTerminal() {
  const char* term = std::getenv("TERM");
  return ::isatty(2) != 0 && !(term != nullptr && std::strcmp(term, "dumb") == 0);
}

int outcomeExit(const proto::JobStatus& job, bool exit_status) {
  if (!exit_status) return toInt(ExitCode::kOk);
  switch (job.state) {
    case proto::JobState::kFailed:
      return toInt(ExitCode::kJobFailed);
    case proto::JobState::kCancelled:
      return toInt(ExitCode::kCancelled);
    default:
      return toInt(ExitCode::kOk);
  }
}

}  // namespace

int cmdWatch(const GlobalOptions& o, const WatchArgs& args) {
  const bool tty = stderrIsTerminal();
  const bool show = !o.json && !o.quiet && !args.no_progress;
  // On a terminal: a bar redrawn on stderr. Otherwise plain lines on stdout, one per change, for logs.
  ProgressBar bar(tty ? stderr : stdout, tty);

  Connection c(o);
  const int attempts = 1 + std::max(0, o.retries);
  const auto timeout = std::chrono::milliseconds(std::max<std::int64_t>(1, o.timeout_ms));
  const bool bounded = args.wait_timeout_s > 0;
  const Clock::time_point give_up = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                       std::chrono::duration<double>(args.wait_timeout_s));

  std::optional<proto::JobStatus> job;  // what we hold; its seq is the last applied
  std::string watch_rid;
  std::string status_rid;
  bool awaiting_snapshot = false;  // a watch sent, its reply not yet in
  bool status_outstanding = false;
  bool need_watch = true;
  int failures = 0;

  auto applied = [&](const Received& r) {
    if (o.json) printJsonLine(r.body);
    if (show) bar.update(*job);
  };
  auto askStatus = [&] {
    proto::Request req = c.makeRequest(proto::StatusRequest{args.job_id});
    status_rid = req.request_id;
    status_outstanding = true;
    c.send(req);
  };

  while (!job || !proto::isTerminal(job->state)) {
    const Clock::time_point now = Clock::now();
    if (bounded && now >= give_up) {
      bar.finish();
      Error e;
      e.code = ErrorCode::kUnavailable;
      e.message = "job " + args.job_id + " is still " +
                  (job ? std::string(proto::jobStateName(job->state)) : std::string("unknown")) + " after " +
                  std::to_string(args.wait_timeout_s) + " s (--wait-timeout-s)";
      return report(o, localFailure(ExitCode::kWatchTimeout, "timeout", e));
    }
    if (need_watch) {
      c.reopen();
      proto::Request req = c.makeRequest(proto::WatchRequest{args.job_id});
      watch_rid = req.request_id;
      status_rid.clear();
      status_outstanding = false;
      awaiting_snapshot = true;
      need_watch = false;
      c.send(req);
    }
    auto wait = timeout;
    if (bounded) {
      wait = std::min(wait, std::chrono::duration_cast<std::chrono::milliseconds>(give_up - now) +
                                std::chrono::milliseconds(1));
    }
    const Clock::time_point waited_from = Clock::now();
    std::optional<Result<Received>> got = c.receive(wait);
    if (!got) {
      if (Clock::now() - waited_from < timeout) continue;  // only the --wait-timeout-s bound ran out
      if (awaiting_snapshot || status_outstanding) {
        if (++failures >= attempts) {
          bar.finish();
          return report(o, transportFailure(unreachableError(o, attempts)));
        }
        need_watch = true;  // a new socket and a new watch
      } else {
        askStatus();  // a quiet stream: is the job still going, and is the server still there?
      }
      continue;
    }
    if (!*got) {
      bar.finish();
      return report(o, transportFailure(got->error()));
    }
    Received& r = **got;
    const std::string& rid = r.reply.request_id;
    if (rid != watch_rid && (status_rid.empty() || rid != status_rid))
      continue;  // stale: an earlier socket's
    if (const auto* e = std::get_if<Error>(&r.reply.body)) {
      bar.finish();
      return report(o, serverFailure(*e));
    }
    failures = 0;
    if (const auto* w = std::get_if<proto::WatchReply>(&r.reply.body)) {
      awaiting_snapshot = false;
      if (!job || w->job.seq >= job->seq) {
        job = w->job;
        applied(r);
      }
    } else if (const auto* s = std::get_if<proto::StatusReply>(&r.reply.body)) {
      status_outstanding = false;
      if (!job || s->job.seq > job->seq) {
        job = s->job;
        applied(r);
      }
    } else if (const auto* ev = std::get_if<proto::ProgressEvent>(&r.reply.body)) {
      if (!job || ev->seq <= job->seq) continue;  // a repeat (or an event before the snapshot)
      if (ev->seq > job->seq + 1) {
        // A gap: events were dropped. Re-sync from a status snapshot; later events still apply on top.
        if (!status_outstanding) askStatus();
        continue;
      }
      job->seq = ev->seq;
      job->state = ev->state;
      job->progress = ev->progress;
      job->error = ev->error;
      applied(r);
    }
  }
  bar.finish();
  if (!o.json && !o.quiet) {
    std::cout << job->job_id << "  " << proto::jobStateName(job->state);
    if (job->error) std::cout << "  " << *job->error;
    std::cout << "\n";
  } else if (o.quiet && !o.json) {
    std::cout << proto::jobStateName(job->state) << "\n";
  }
  return outcomeExit(*job, args.exit_status);
}

}  // namespace runout::client
