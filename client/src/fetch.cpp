// `runout fetch`: copies files of a COMPLETED job into a folder, chunk by chunk (PROTOCOL.md 5.9), with
// credit-based flow control (zguide ch.7, "Transferring Files"): at most `credit` chunk requests are in
// flight, chunk k is asked for only once the chunks below k - credit have arrived, so the server never
// holds more than credit x chunk bytes for us and a slow disk here slows the server's sending, not its
// memory. The first chunk (which tells the file's size) and any chunk after a hitch (a timeout, an error
// reply, an unexpected reply) go one at a time as Lazy Pirate requests (fetch changes nothing).
// A file is written to ".NAME.part" in the folder and renamed to NAME once complete, so a NAME that exists
// is whole.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "client/commands.h"

namespace runout::client {

namespace {

namespace fs = std::filesystem;

Error ioError(std::string message) {
  Error e;
  e.code = ErrorCode::kIo;
  e.message = std::move(message);
  return e;
}

/// Bytes of chunks a fetch keeps in flight: half of runoutd's default reply credit per connection
/// (--max-peer-queued-bytes, 16 MiB), so other replies still fit.
constexpr std::uint64_t kCreditBytes = std::uint64_t{8} << 20;

/// Pipelined chunks from `offset` to `total` with the credit above; returns the offset reached (the
/// caller goes on one chunk at a time from there after a hitch). False in `write_ok` when writing failed.
std::uint64_t fetchPipelined(Connection& c, const FetchArgs& args, const std::string& name,
                             std::uint64_t offset, std::uint64_t total, std::ofstream& out, bool& write_ok) {
  const std::uint64_t chunk = std::max<std::uint64_t>(1, args.chunk_bytes);
  const std::size_t credit = static_cast<std::size_t>(std::clamp<std::uint64_t>(kCreditBytes / chunk, 1, 8));
  const auto timeout = std::chrono::milliseconds(std::max<std::int64_t>(1, c.options().timeout_ms));
  std::deque<std::pair<std::string, std::uint64_t>> in_flight;  // request id, offset
  std::uint64_t requested = offset;
  write_ok = true;
  while (offset < total) {
    while (in_flight.size() < credit && requested < total) {
      proto::Request req = c.makeRequest(proto::FetchRequest{args.job_id, name, requested, chunk});
      c.send(req);
      in_flight.emplace_back(req.request_id, requested);
      requested += std::min(chunk, total - requested);
    }
    std::optional<Result<Received>> got = c.receive(timeout);
    if (!got || !*got) break;
    const Received& r = **got;
    if (r.reply.request_id != in_flight.front().first) {
      // A late reply to an earlier request, or one of ours out of order: order is all this loop trusts.
      bool ours = false;
      for (const auto& f : in_flight) ours = ours || f.first == r.reply.request_id;
      if (ours) break;
      continue;
    }
    const auto* reply = std::get_if<proto::FetchReply>(&r.reply.body);
    if (reply == nullptr || reply->offset != offset || reply->file != name || reply->total_bytes != total ||
        reply->chunk.empty() || offset + reply->chunk.size() > total) {
      break;  // an error reply or an odd chunk: the one-at-a-time path reports or retries it
    }
    out.write(reply->chunk.data(), static_cast<std::streamsize>(reply->chunk.size()));
    if (!out) {
      write_ok = false;
      return offset;
    }
    offset += reply->chunk.size();
    in_flight.pop_front();
  }
  return offset;
}

}  // namespace

/// Fetches one file into dir/name; the byte count in `bytes`.
std::optional<Failure> fetchFile(Connection& c, const GlobalOptions& o, const FetchArgs& args,
                                 const std::string& name, std::uint64_t& bytes) {
  const fs::path dir(args.out_dir);
  const fs::path part = dir / ("." + name + ".part");
  const fs::path final_path = dir / name;
  std::ofstream out(part, std::ios::binary | std::ios::trunc);
  if (!out) return localFailure(ExitCode::kIo, "io", ioError("cannot write " + part.string()));
  std::uint64_t offset = 0;
  std::optional<std::uint64_t> total;
  while (true) {
    if (total && offset < *total) {
      bool write_ok = true;
      offset = fetchPipelined(c, args, name, offset, *total, out, write_ok);
      if (!write_ok) return localFailure(ExitCode::kIo, "io", ioError("cannot write " + part.string()));
      if (offset == *total) break;
    }
    Received r;
    if (auto f = callServer(c, proto::FetchRequest{args.job_id, name, offset, args.chunk_bytes}, r)) {
      out.close();
      std::error_code ec;
      fs::remove(part, ec);
      f->error.message += " (fetching " + name + " at byte " + std::to_string(offset) + ")";
      return f;
    }
    const auto& chunk = std::get<proto::FetchReply>(r.reply.body);
    if (chunk.offset != offset || chunk.file != name || (total && *total != chunk.total_bytes) ||
        offset + chunk.chunk.size() > chunk.total_bytes) {
      out.close();
      std::error_code ec;
      fs::remove(part, ec);
      Error e;
      e.code = ErrorCode::kBadEnvelope;
      e.message = "inconsistent fetch reply for " + name + " at byte " + std::to_string(offset);
      return transportFailure(e);
    }
    total = chunk.total_bytes;
    out.write(chunk.chunk.data(), static_cast<std::streamsize>(chunk.chunk.size()));
    if (!out) return localFailure(ExitCode::kIo, "io", ioError("cannot write " + part.string()));
    offset += chunk.chunk.size();
    if (chunk.eof || offset == chunk.total_bytes) break;
    if (chunk.chunk.empty()) {
      Error e;
      e.code = ErrorCode::kBadEnvelope;
      e.message = "empty chunk before the end of " + name;
      return transportFailure(e);
    }
  }
  out.close();
  if (!out) return localFailure(ExitCode::kIo, "io", ioError("cannot write " + part.string()));
  std::error_code ec;
  fs::rename(part, final_path, ec);
  if (ec)
    return localFailure(ExitCode::kIo, "io",
                        ioError("cannot rename to " + final_path.string() + ": " + ec.message()));
  bytes = offset;
  (void)o;
  return std::nullopt;
}

int cmdFetch(const GlobalOptions& o, const FetchArgs& args) {
  std::error_code ec;
  fs::create_directories(args.out_dir, ec);
  if (ec)
    return report(
        o, localFailure(ExitCode::kIo, "io", ioError("cannot create " + args.out_dir + ": " + ec.message())));
  Connection c(o);
  std::vector<std::string> names = args.files;
  if (names.empty()) {
    Received r;
    if (auto f = callServer(c, proto::ResultRequest{args.job_id}, r)) return report(o, *f);
    for (const auto& file : std::get<proto::ResultReply>(r.reply.body).files) names.push_back(file.name);
  }
  for (const std::string& name : names) {
    // A file name is never a path (PROTOCOL.md 3); refuse one before it can escape the folder.
    if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..") {
      Error e;
      e.code = ErrorCode::kInvalidArgument;
      e.message = "'" + name + "' is not a file name";
      e.path = "/file";
      return report(o, localFailure(ExitCode::kUsage, "invalid_argument", e));
    }
    std::uint64_t bytes = 0;
    if (auto f = fetchFile(c, o, args, name, bytes)) return report(o, *f);
    const std::string path = (fs::path(args.out_dir) / name).string();
    if (o.json) {
      printJsonLine(
          {{"ok", true}, {"job_id", args.job_id}, {"file", name}, {"path", path}, {"size_bytes", bytes}});
    } else if (o.quiet) {
      std::cout << path << "\n";
    } else {
      std::cout << path << "  " << bytes << " B\n";
    }
  }
  return toInt(ExitCode::kOk);
}

}  // namespace runout::client
