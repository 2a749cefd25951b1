// Opening a job's result file for `fetch` and listing them for `result` without trusting the folder: a
// job folder is written by a worker process running a user's config, so the server serves only what it
// would have written itself. Internal to runoutd.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "shared/base/status.h"

namespace runout::runoutd {

/// An open result file; closes its descriptor.
class ResultFile {
 public:
  ResultFile(int fd, std::uint64_t size) : fd_(fd), size_(size) {}
  ResultFile(ResultFile&& o) noexcept : fd_(o.fd_), size_(o.size_) { o.fd_ = -1; }
  ResultFile& operator=(ResultFile&&) = delete;
  ~ResultFile();
  /// Size when opened [bytes].
  std::uint64_t size() const { return size_; }
  /// Reads `n` bytes at `offset` into out (resized); kIo on a short read.
  Result<bool> readAt(std::uint64_t offset, std::uint64_t n, std::string& out) const;

 private:
  int fd_;
  std::uint64_t size_;
};

/// Opens `path` with O_NOFOLLOW (a symbolic link is refused, not followed) and accepts only a regular
/// file owned by this process's user with one link (a hard link planted to another file is refused).
/// kNotFound for anything else, so a refused file looks like an absent one.
Result<ResultFile> openResultFile(const std::filesystem::path& path);

/// Whether a directory entry is a file `result` may list: the same rule as openResultFile, from lstat.
bool isServedFile(const std::filesystem::path& path);

}  // namespace runout::runoutd
