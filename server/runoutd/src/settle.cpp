// Store failures at a job's end (server_impl.h, docs/server.md "Store safety"): when the store cannot
// record that a job ended (a full disk, an I/O error), the job would stay RUNNING with no worker behind
// it. Instead the call is retried about once a second; after kSettleTries failures of the original
// call the job is failed instead ("could not record ..."), and that is retried until it succeeds (a
// FAILED record needs the disk too: nothing else is safe to do). The alternative of failing the job at
// once was rejected: a short hiccup (a busy lock, a moment of a full disk) would throw away a finished
// result.
#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <iostream>
#include <vector>

#include "server_impl.h"

namespace runout::runoutd {

namespace {

// Tries of the original store call before the job is failed instead.
constexpr int kSettleTries = 3;
constexpr auto kSettleInterval = std::chrono::seconds(1);
// Below this much free space in the data directory no job is started: a job started on a full disk
// would only fail (its config, results and the store's records all need room), so the queue waits and
// the once-a-second schedule() resumes it when space returns. 8 MiB covers the store's few pages and a
// small job's files; it is a guard against burning the queue, not a promise that a job's output fits.
constexpr std::uint64_t kMinFreeBytes = std::uint64_t{8} << 20;
// The reserve: a file of this size in the data directory, given up when the store cannot record a job's
// end, so that the record (a few pages of WAL) fits even on a disk another process filled to the last
// byte. Without it a job would stay RUNNING in the store for as long as the disk stays full.
constexpr std::size_t kReserveBytes = std::size_t{4} << 20;
constexpr const char* kReserveName = "store.reserve";

}  // namespace

void ServerImpl::settleLater(const std::string& job_id, std::function<Result<store::JobRecord>()> record,
                             std::string failure, const Error& error) {
  // First give up the reserve and try once more at once: on a full disk that is what lets it through.
  if (releaseReserve()) {
    auto done = record();
    if (done) {
      std::cerr << "runoutd: recorded the end of " << job_id << " in the reserved space (" << error.describe()
                << " before)" << std::endl;
      emitState(*done);
      schedule_needed_ = true;
      return;
    }
  }
  std::cerr << "runoutd: cannot record the end of " << job_id << " (retrying): " << error.describe()
            << std::endl;
  settlements_.push_back({job_id, std::move(failure), std::move(record), 1, Clock::now() + kSettleInterval});
}

void ServerImpl::retrySettlements() {
  const auto now = Clock::now();
  for (std::size_t i = 0; i < settlements_.size();) {
    Settlement& s = settlements_[i];
    if (now < s.next_try) {
      ++i;
      continue;
    }
    auto done = s.record();
    if (done) {
      std::cerr << "runoutd: recorded the end of " << s.job_id << " after " << s.tries + 1
                << " tries: " << store::jobStateName(done->state) << std::endl;
      emitState(*done);
      schedule_needed_ = true;
      settlements_.erase(settlements_.begin() + static_cast<std::ptrdiff_t>(i));
      continue;
    }
    // Already ended another way (a conflict: the job is terminal): nothing left to record.
    if (store::isConflict(done.error())) {
      settlements_.erase(settlements_.begin() + static_cast<std::ptrdiff_t>(i));
      continue;
    }
    ++s.tries;
    s.next_try = now + kSettleInterval;
    if (s.tries == kSettleTries) {
      const std::string reason = s.failure + ": " + done.error().message;
      const std::string id = s.job_id;
      s.record = [this, id, reason] { return store_.markFailed(id, reason); };
      std::cerr << "runoutd: failing " << id << " instead: " << reason << std::endl;
    } else if (s.tries % 30 == 0) {
      std::cerr << "runoutd: still cannot record the end of " << s.job_id << " (" << s.tries
                << " tries): " << done.error().describe() << std::endl;
    }
    ++i;
  }
}

bool ServerImpl::releaseReserve() {
  const std::string path = (std::filesystem::path(options_.data_dir) / kReserveName).string();
  if (::unlink(path.c_str()) != 0) return false;
  std::cerr << "runoutd: released the " << kReserveBytes / (1024 * 1024) << " MiB reserve (" << path << ")"
            << std::endl;
  return true;
}

void ServerImpl::ensureReserve() {
  const std::string path = (std::filesystem::path(options_.data_dir) / kReserveName).string();
  if (::access(path.c_str(), F_OK) == 0) return;
  struct statvfs vfs {};
  if (::statvfs(options_.data_dir.c_str(), &vfs) != 0) return;
  if (static_cast<std::uint64_t>(vfs.f_bavail) * vfs.f_frsize < kMinFreeBytes + kReserveBytes) return;
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) return;
  // Written, not fallocate()d: the blocks must really be taken (tmpfs and some file systems lack it).
  const std::vector<char> zeros(1 << 16, 0);
  bool ok = true;
  for (std::size_t done = 0; ok && done < kReserveBytes; done += zeros.size()) {
    ok = ::write(fd, zeros.data(), zeros.size()) == static_cast<ssize_t>(zeros.size());
  }
  ok = ok && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok || ::rename(tmp.c_str(), path.c_str()) != 0) ::unlink(tmp.c_str());
}

bool ServerImpl::diskHasRoom() {
  struct statvfs vfs {};
  if (::statvfs(options_.data_dir.c_str(), &vfs) != 0) return true;  // cannot tell: let the store decide
  const std::uint64_t free_bytes = static_cast<std::uint64_t>(vfs.f_bavail) * vfs.f_frsize;
  const bool room = free_bytes >= kMinFreeBytes;
  if (room != disk_had_room_) {
    disk_had_room_ = room;
    std::cerr << "runoutd: " << options_.data_dir << (room ? " has room again" : " is nearly full") << " ("
              << free_bytes / 1024 << " KiB free): " << (room ? "starting jobs again" : "not starting jobs")
              << std::endl;
  }
  return room;
}

}  // namespace runout::runoutd
