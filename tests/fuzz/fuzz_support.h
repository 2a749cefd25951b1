// Helpers shared by the libFuzzer harnesses of tests/fuzz/ (docs/fuzzing.md): how a fuzz input becomes
// ZeroMQ frames, and how a harness reports a broken invariant (abort, so libFuzzer saves the input and the
// replay test fails on it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "shared/base/status.h"

namespace runout::fuzz {

/// Byte that separates frames in a fuzz input (ASCII "record separator"). One byte, so that mutations
/// insert and remove frame boundaries easily; JSON never contains it raw (a control character outside a
/// string is not JSON, inside one it must be escaped), so no valid body is lost to the split. A length
/// prefix per frame was rejected: most mutations would break the lengths and the body would rarely parse.
inline constexpr char kFrameSeparator = '\x1e';

/// The frames of a fuzz input: the bytes split at every kFrameSeparator (n separators give n + 1 frames;
/// an empty input gives no frame at all, so the "no frames" path is reachable too).
inline std::vector<std::string> splitFrames(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> frames;
  if (size == 0) return frames;
  std::string current;
  for (std::size_t i = 0; i < size; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c == kFrameSeparator) {
      frames.push_back(std::move(current));
      current.clear();
    } else {
      current.push_back(c);
    }
  }
  frames.push_back(std::move(current));
  return frames;
}

/// A broken invariant: prints what and aborts (libFuzzer then writes the input as crash-<sha1>).
[[noreturn]] inline void fail(std::string_view what, std::string_view detail = {}) {
  std::fprintf(stderr, "fuzz invariant broken: %.*s\n", static_cast<int>(what.size()), what.data());
  if (!detail.empty()) std::fprintf(stderr, "  %.*s\n", static_cast<int>(detail.size()), detail.data());
  std::abort();
}

/// Checks the shape every error of a decoder must have (the developers' guide: a clear error naming the
/// field): a code that is not internal (an internal error is a bug by definition), a non-empty message,
/// and a path that is empty or a JSON pointer ("/config/mu_p").
inline void checkInputError(const Error& error, std::string_view where) {
  if (error.code == ErrorCode::kInternal || error.code == ErrorCode::kOk) {
    fail(where, "error code " + std::string(errorCodeName(error.code)) + ": " + error.describe());
  }
  if (error.message.empty()) fail(where, "error without a message at " + error.path);
  if (!error.path.empty() && error.path[0] != '/')
    fail(where, "error path is not a JSON pointer: " + error.path);
}

}  // namespace runout::fuzz
