// Errors as values: every user-facing failure carries a stable code, a message and, for input errors,
// the JSON path of the field at fault.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace runout {

/// Stable error codes. Their string names (errorCodeName) are part of the wire protocol: never renumber.
enum class ErrorCode {
  kOk = 0,
  kParseError,       ///< not valid JSON (or not decodable at all)
  kWrongType,        ///< a field has the wrong JSON type
  kMissingField,     ///< a required field is absent
  kUnknownField,     ///< a field that the schema does not know (usually a typo)
  kOutOfRange,       ///< a value outside its allowed range
  kInvalidArgument,  ///< a combination of values that cannot be used together
  kLimitExceeded,    ///< a size limit (grains, bytes) was exceeded
  kNumerical,        ///< the simulation met a NaN, infinity or runaway overlap
  kCancelled,        ///< stopped on request
  kIo,               ///< a file could not be read or written
  kInternal,         ///< a bug: please report
  // Service codes (proto/PROTOCOL.md, "Error codes").
  kBadEnvelope,      ///< a message without the protocol signature frame or without its JSON frame
  kUnknownRequest,   ///< a request type this server does not know
  kNotFound,         ///< no such job, sweep or file
  kForbidden,        ///< the job belongs to another user, or the user is not the authenticated one
  kConflict,         ///< not possible in the job's current state, or an idempotency key reused differently
  kUnavailable,      ///< the server cannot take the request now (shutting down, queue full): retry later
  kVersionMismatch,  ///< the peer speaks another protocol version
  kQuotaExceeded,    ///< a per-user quota (queued jobs, core-hours) is used up; the message names the limit
};

/// Lower-case, stable name of a code, e.g. "out_of_range".
std::string_view errorCodeName(ErrorCode code);

/// One error: what went wrong and where.
struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;  ///< human-readable, names the allowed range where there is one
  std::string path;     ///< JSON path of the offending field ("/mu_p"), empty when not about input

  /// "path: message" (or just the message when there is no path).
  std::string describe() const { return path.empty() ? message : path + ": " + message; }
};

/// A value or an error. Minimal on purpose (std::expected is C++23; Debian 12's GCC 12 lacks it).
template <class T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() { return std::get<0>(v_); }
  const T& value() const { return std::get<0>(v_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() { return value(); }
  const T& operator*() const { return value(); }
  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

}  // namespace runout
