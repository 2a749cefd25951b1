#include "shared/base/status.h"

namespace runout {

std::string_view errorCodeName(ErrorCode code) {
  switch (code) {
    case ErrorCode::kOk:
      return "ok";
    case ErrorCode::kParseError:
      return "parse_error";
    case ErrorCode::kWrongType:
      return "wrong_type";
    case ErrorCode::kMissingField:
      return "missing_field";
    case ErrorCode::kUnknownField:
      return "unknown_field";
    case ErrorCode::kOutOfRange:
      return "out_of_range";
    case ErrorCode::kInvalidArgument:
      return "invalid_argument";
    case ErrorCode::kLimitExceeded:
      return "limit_exceeded";
    case ErrorCode::kNumerical:
      return "numerical";
    case ErrorCode::kCancelled:
      return "cancelled";
    case ErrorCode::kIo:
      return "io";
    case ErrorCode::kInternal:
      return "internal";
    case ErrorCode::kBadEnvelope:
      return "bad_envelope";
    case ErrorCode::kUnknownRequest:
      return "unknown_request";
    case ErrorCode::kNotFound:
      return "not_found";
    case ErrorCode::kForbidden:
      return "forbidden";
    case ErrorCode::kConflict:
      return "conflict";
    case ErrorCode::kUnavailable:
      return "unavailable";
    case ErrorCode::kVersionMismatch:
      return "version_mismatch";
    case ErrorCode::kQuotaExceeded:
      return "quota_exceeded";
  }
  return "internal";
}

}  // namespace runout
