// `runout fetch`: copies files of a COMPLETED job into a folder, chunk by chunk (PROTOCOL.md 5.9): one
// chunk in flight at a time (ask, receive, write, ask for the next at offset + size), so neither side holds
// more than one chunk. Each chunk is its own request and is retried as Lazy Pirate (fetch changes nothing).
// A file is written to ".NAME.part" in the folder and renamed to NAME once complete, so a NAME that exists
// is whole.
#include <cstdio>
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
