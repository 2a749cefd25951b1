// Per-attempt worker secrets: see server/runoutd/worker_auth.h.
#include "server/runoutd/worker_auth.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "shared/base/hex.h"

namespace runout::runoutd {

Result<std::string> newWorkerSecret() {
  unsigned char bytes[32];
  const int fd = ::open("/dev/urandom", O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    return Error{ErrorCode::kIo, std::string("cannot open /dev/urandom: ") + std::strerror(errno), ""};
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = ::read(fd, bytes + got, sizeof bytes - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      return Error{ErrorCode::kIo, "short read from /dev/urandom", ""};
    }
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return toHex(bytes);
}

bool secretsEqual(std::string_view a, std::string_view b) {
  if (a.size() != b.size() || a.empty()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return diff == 0;
}

std::optional<std::string> takeWorkerSecretFromEnv() {
  char* value = std::getenv(kWorkerSecretEnv);
  if (value == nullptr) return std::nullopt;
  std::string secret(value);
  // getenv points into the environment block that /proc/self/environ shows: blank it there, then unset.
  std::memset(value, 'x', std::strlen(value));
  ::unsetenv(kWorkerSecretEnv);
  return secret;
}

}  // namespace runout::runoutd
