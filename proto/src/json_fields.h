// Private to proto/: reading the members of a JSON object in a fixed order with JSON-path errors.
// The message codecs (messages.cpp, replies.cpp, sweep.cpp) and the envelope use it; column_config.cpp
// keeps its own copy of the few formatting helpers because its checks predate this file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "shared/base/status.h"

namespace runout::proto::detail {

using Json = nlohmann::json;

/// Shortest text that reads back as the same double ("0.002", "1e-06").
std::string formatNumber(double v);

/// `base` + "/" + the RFC 6901 token of `key` ("~" -> "~0", "/" -> "~1").
std::string childPath(const std::string& base, std::string_view key);
std::string childPath(const std::string& base, std::size_t index);

/// What a value is, for "expected X, got Y": numbers and booleans show themselves, others their type.
std::string describeValue(const Json& v);

/// Compact JSON text that never throws: invalid UTF-8 in a string (a Json built in C++, not parsed) is
/// replaced by U+FFFD, where nlohmann's plain dump() would throw.
inline std::string dumpSafe(const Json& v) { return v.dump(-1, ' ', false, Json::error_handler_t::replace); }

/// Printable, truncated form of untrusted text for messages ("RUNOUT\x00...").
std::string quoteBytes(std::string_view bytes, std::size_t max_bytes = 32);

inline Error makeError(ErrorCode code, std::string path, std::string message) {
  return Error{code, std::move(message), std::move(path)};
}

/// The rules a string field must follow. Lengths are in bytes.
enum class TextRule {
  kAny,        ///< any string up to 4096 bytes
  kName,       ///< user, job, sweep ids: 1-64 of [A-Za-z0-9._-], not starting with '.' or '-'
  kFileName,   ///< a file of a job's folder: like kName, up to 128 bytes
  kToken,      ///< request ids and idempotency keys: 1-128 printable ASCII bytes, no space
  kTimestamp,  ///< ISO-8601 UTC: "2026-12-13T16:43:55Z" or with a fraction ".123Z"
};

/// Empty when `text` follows `rule`, else what is wrong ("must be 1-64 characters ...").
std::string checkText(std::string_view text, TextRule rule);

/// Whether a member must be present. An optional member given as null counts as absent (clients in
/// languages with a None write it that way).
enum class Presence { kRequired, kOptional };

/// Reads the members of one JSON object, latching the first error: after a failure every reader
/// returns its default, so a decoder reads all fields straight down and checks ok() once at the end.
/// The order of the calls is the order of the checks, which keeps the reported error deterministic.
class Fields {
 public:
  /// `object` must be a JSON object; `path` is its JSON path ("" for the document).
  Fields(const Json& object, std::string path) : obj_(object), path_(std::move(path)) {}

  bool ok() const { return !error_; }
  const Error& error() const { return *error_; }
  /// Records `e` unless an error is already recorded.
  void fail(Error e);
  const std::string& path() const { return path_; }
  std::string pathOf(std::string_view key) const { return childPath(path_, key); }

  /// unknown_field for the first member (in key order) not in `known`.
  void rejectUnknown(std::initializer_list<std::string_view> known);
  void rejectUnknown(const std::string_view* known, std::size_t count);

  /// The member, or nullptr when absent, null (optional members) or after an error; missing_field when
  /// a required member is absent.
  const Json* get(std::string_view key, Presence presence);

  std::string text(std::string_view key, TextRule rule);  ///< required string
  std::optional<std::string> optText(std::string_view key, TextRule rule);
  bool boolean(std::string_view key, Presence presence, bool fallback = false);
  /// An integer (a float literal without fraction, up to 2^53, counts) in [lo, hi].
  std::uint64_t unsignedInt(std::string_view key, Presence presence, std::uint64_t fallback, std::uint64_t lo,
                            std::uint64_t hi);
  std::int64_t signedInt(std::string_view key, Presence presence, std::int64_t fallback, std::int64_t lo,
                         std::int64_t hi);
  /// A finite number in [lo, hi].
  double real(std::string_view key, Presence presence, double fallback, double lo, double hi);
  std::optional<double> optReal(std::string_view key, double lo, double hi);
  /// Milliseconds since the Unix epoch from an ISO-8601 UTC string.
  std::optional<std::int64_t> optTimestamp(std::string_view key);
  std::int64_t timestamp(std::string_view key);
  const Json* object(std::string_view key, Presence presence);  ///< wrong_type unless an object
  const Json* array(std::string_view key, Presence presence);   ///< wrong_type unless an array

 private:
  std::optional<std::string> readText(const Json* v, std::string_view key, TextRule rule);

  const Json& obj_;
  std::string path_;
  std::optional<Error> error_;
};

/// wrong_type at `path` unless `v` is an object.
std::optional<Error> requireObject(const Json& v, const std::string& path);

}  // namespace runout::proto::detail
