// The server's side of a remote worker's file upload (docs/server.md "Remote workers"): chunks of an
// attempt's result files, each with its SHA-256, appended to FOLDER/NAME.part in order, then the whole
// file checked against its SHA-256 and renamed to FOLDER/NAME; at the job's end the committed files move
// into the job folder, where `runout result` and `fetch` read them exactly as after a local run.
//
// Resumable: a chunk is taken only at the offset the receiver holds; any other offset (a chunk sent
// again after a reconnect, or one that overtook a lost one) is answered with the held offset and not
// written, so the worker goes on from there. A chunk whose checksum does not match is not written either.
//
// Bounded: a chunk is at most max_chunk_bytes, an attempt uploads at most max_files files and
// max_total_bytes bytes together (the job's output bound); past a bound the upload is refused (an Error
// that fails the job), never buffered. Pure file I/O, no sockets: tested alone.
#pragma once

#include <sodium.h>

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "shared/base/status.h"

namespace runout::runoutd {

/// What a remote attempt may make the server hold.
struct UploadLimits {
  std::uint64_t max_chunk_bytes = std::uint64_t{1} << 20;  ///< one chunk [bytes]
  std::uint64_t max_files = 64;                            ///< files of one attempt
  std::uint64_t max_total_bytes = std::uint64_t{4} << 30;  ///< all files of one attempt [bytes]
  std::uint64_t max_bad_chunks = 64;                       ///< checksum mismatches before it is refused
};

/// The answer to one chunk or file end.
struct UploadAck {
  std::uint64_t offset = 0;  ///< bytes of the file held now: the worker sends from here
  bool committed = false;    ///< the file is complete and checked
};

/// The files of one attempt as they arrive. One per remote attempt; used from the poll-loop thread.
class UploadReceiver {
 public:
  UploadReceiver(std::string folder, UploadLimits limits) : folder_(std::move(folder)), limits_(limits) {}
  ~UploadReceiver();
  UploadReceiver(const UploadReceiver&) = delete;
  UploadReceiver& operator=(const UploadReceiver&) = delete;

  /// Bytes [offset, offset + data.size()) of `name`, whose SHA-256 the worker says is `sha256_hex`.
  /// Errors (kLimitExceeded, kInvalidArgument, kIo) refuse the upload: the caller fails the job.
  Result<UploadAck> chunk(std::string_view name, std::uint64_t offset, std::string_view data,
                          std::string_view sha256_hex);
  /// The file is complete at `size` bytes with SHA-256 `sha256_hex`. A size the receiver does not hold
  /// yet is answered with the held offset (more chunks are on the way); a checksum that does not match
  /// discards the file (offset 0: the worker sends it again, counted as a bad chunk).
  Result<UploadAck> finish(std::string_view name, std::uint64_t size, std::string_view sha256_hex);
  /// True when every name is committed (and there is at least one).
  bool allCommitted(const std::vector<std::string>& names) const;
  /// Renames the committed `names` into `job_folder` (replacing files of an earlier attempt there) and
  /// removes this attempt's folder.
  Result<bool> moveInto(const std::string& job_folder, const std::vector<std::string>& names);
  /// Removes the folder and everything in it (a lost or failed attempt).
  void discard();
  std::uint64_t totalBytes() const { return total_; }

 private:
  struct File {
    std::uint64_t size = 0;
    bool committed = false;
    crypto_hash_sha256_state hash{};
  };
  Result<File*> open(std::string_view name);

  std::string folder_;
  UploadLimits limits_;
  std::map<std::string, File, std::less<>> files_;
  std::uint64_t total_ = 0;
  std::uint64_t bad_chunks_ = 0;
  bool made_ = false;
};

}  // namespace runout::runoutd
