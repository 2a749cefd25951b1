#include "server/runoutd/upload_receiver.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "server/runoutd/remote_protocol.h"
#include "shared/base/hex.h"

namespace runout::runoutd {

namespace fs = std::filesystem;

namespace {

Error refused(ErrorCode code, const std::string& what) { return Error{code, "upload refused: " + what, ""}; }

}  // namespace

UploadReceiver::~UploadReceiver() = default;

Result<UploadReceiver::File*> UploadReceiver::open(std::string_view name) {
  if (!isUploadableName(name)) {
    return refused(
        ErrorCode::kInvalidArgument,
        "file name \"" + std::string(name.substr(0, 64)) +
            "\" is not 1-128 characters of [A-Za-z0-9._-] not starting with '.' (or is manifest.json)");
  }
  auto it = files_.find(name);
  if (it != files_.end()) return &it->second;
  if (files_.size() >= limits_.max_files) {
    return refused(ErrorCode::kLimitExceeded,
                   "more than " + std::to_string(limits_.max_files) + " files (remote.max_files)");
  }
  if (!made_) {
    std::error_code ec;
    fs::create_directories(folder_, ec);
    if (ec) return refused(ErrorCode::kIo, "cannot create " + folder_ + ": " + ec.message());
    made_ = true;
  }
  File f;
  crypto_hash_sha256_init(&f.hash);
  // A .part of an earlier try of this attempt's folder would be appended to: start it empty.
  fs::remove(fs::path(folder_) / (std::string(name) + ".part"));
  return &files_.emplace(std::string(name), f).first->second;
}

Result<UploadAck> UploadReceiver::chunk(std::string_view name, std::uint64_t offset, std::string_view data,
                                        std::string_view sha256_hex) {
  if (data.size() > limits_.max_chunk_bytes) {
    return refused(ErrorCode::kLimitExceeded,
                   "a chunk of " + std::to_string(data.size()) + " bytes is over the limit of " +
                       std::to_string(limits_.max_chunk_bytes) + " (remote.max_chunk_bytes)");
  }
  auto file = open(name);
  if (!file) return file.error();
  File& f = **file;
  if (f.committed || offset != f.size) return UploadAck{f.size, f.committed};  // resend from the held offset
  if (sha256Hex(data) != sha256_hex) {
    if (++bad_chunks_ > limits_.max_bad_chunks) {
      return refused(ErrorCode::kInvalidArgument,
                     "more than " + std::to_string(limits_.max_bad_chunks) + " chunks with a wrong checksum");
    }
    return UploadAck{f.size, false};
  }
  if (total_ + data.size() > limits_.max_total_bytes) {
    return refused(ErrorCode::kLimitExceeded, "the job's files are over " +
                                                  std::to_string(limits_.max_total_bytes) +
                                                  " bytes together (remote.max_job_output_bytes)");
  }
  const std::string path = (fs::path(folder_) / (std::string(name) + ".part")).string();
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_NOFOLLOW | O_CLOEXEC, 0600);
  if (fd < 0) return refused(ErrorCode::kIo, "cannot open " + path + ": " + std::strerror(errno));
  std::size_t written = 0;
  while (written < data.size()) {
    const ssize_t n = ::write(fd, data.data() + written, data.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      // The bytes that did get out are cut off again, so the held offset stays the truth.
      if (::truncate(path.c_str(), static_cast<off_t>(f.size)) != 0) {
      }
      return refused(ErrorCode::kIo, "cannot write " + path + ": " + why);
    }
    written += static_cast<std::size_t>(n);
  }
  ::close(fd);
  crypto_hash_sha256_update(&f.hash, reinterpret_cast<const unsigned char*>(data.data()), data.size());
  f.size += data.size();
  total_ += data.size();
  return UploadAck{f.size, false};
}

Result<UploadAck> UploadReceiver::finish(std::string_view name, std::uint64_t size,
                                         std::string_view sha256_hex) {
  auto file = open(name);
  if (!file) return file.error();
  File& f = **file;
  if (f.committed || size != f.size) return UploadAck{f.size, f.committed};
  crypto_hash_sha256_state copy = f.hash;
  unsigned char digest[crypto_hash_sha256_BYTES];
  crypto_hash_sha256_final(&copy, digest);
  const fs::path part = fs::path(folder_) / (std::string(name) + ".part");
  if (toHex(digest) != sha256_hex) {
    if (++bad_chunks_ > limits_.max_bad_chunks) {
      return refused(ErrorCode::kInvalidArgument, std::string(name) +
                                                      ": the whole file's checksum did not match " +
                                                      std::to_string(limits_.max_bad_chunks) + " times");
    }
    std::error_code ec;
    fs::remove(part, ec);
    total_ -= f.size;
    f.size = 0;
    crypto_hash_sha256_init(&f.hash);
    return UploadAck{0, false};
  }
  std::error_code ec;
  if (f.size == 0) {  // an empty file never had a chunk
    const int fd = ::open(part.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd >= 0) ::close(fd);
  }
  fs::rename(part, fs::path(folder_) / std::string(name), ec);
  if (ec) return refused(ErrorCode::kIo, "cannot rename " + part.string() + ": " + ec.message());
  f.committed = true;
  return UploadAck{f.size, true};
}

bool UploadReceiver::allCommitted(const std::vector<std::string>& names) const {
  if (names.empty()) return false;
  for (const auto& n : names) {
    const auto it = files_.find(n);
    if (it == files_.end() || !it->second.committed) return false;
  }
  return true;
}

Result<bool> UploadReceiver::moveInto(const std::string& job_folder, const std::vector<std::string>& names) {
  for (const auto& n : names) {
    std::error_code ec;
    fs::rename(fs::path(folder_) / n, fs::path(job_folder) / n, ec);
    if (ec)
      return Error{ErrorCode::kIo, "cannot move " + n + " into " + job_folder + ": " + ec.message(), ""};
  }
  discard();
  return true;
}

void UploadReceiver::discard() {
  std::error_code ec;
  fs::remove_all(folder_, ec);
  files_.clear();
  total_ = 0;
  made_ = false;
}

}  // namespace runout::runoutd
