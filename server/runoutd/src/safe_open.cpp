// Result files opened without following links: see safe_open.h.
#include "safe_open.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace runout::runoutd {

namespace {

bool servable(const struct stat& st) {
  return S_ISREG(st.st_mode) && st.st_uid == ::geteuid() && st.st_nlink == 1;
}

}  // namespace

ResultFile::~ResultFile() {
  if (fd_ >= 0) ::close(fd_);
}

Result<bool> ResultFile::readAt(std::uint64_t offset, std::uint64_t n, std::string& out) const {
  out.resize(n);
  std::uint64_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd_, out.data() + got, n - got, static_cast<off_t>(offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return Error{ErrorCode::kIo, r < 0 ? std::strerror(errno) : "file shrank while read", ""};
    got += static_cast<std::uint64_t>(r);
  }
  return true;
}

Result<ResultFile> openResultFile(const std::filesystem::path& path) {
  // O_NONBLOCK: a FIFO planted under a result's name must not block the server's only thread in open().
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) return Error{ErrorCode::kNotFound, "no such file", ""};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !servable(st)) {
    ::close(fd);
    return Error{ErrorCode::kNotFound, "not a result file of this server", ""};
  }
  return ResultFile(fd, static_cast<std::uint64_t>(st.st_size));
}

bool isServedFile(const std::filesystem::path& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0 && servable(st);
}

}  // namespace runout::runoutd
