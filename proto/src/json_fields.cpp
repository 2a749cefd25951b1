#include "json_fields.h"

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "proto/messages.h"

namespace runout::proto {
namespace detail {
namespace {

// Integers written as JSON floats (1e6) are accepted only while a double holds them exactly.
constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53
constexpr std::size_t kMaxAnyTextBytes = 4096;
constexpr std::size_t kMaxNameBytes = 64;
constexpr std::size_t kMaxFileNameBytes = 128;
constexpr std::size_t kMaxTokenBytes = 128;

bool isNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
         c == '-';
}

std::string checkName(std::string_view text, std::size_t max_bytes) {
  const std::string rule = "must be 1-" + std::to_string(max_bytes) +
                           " characters of [A-Za-z0-9._-], not starting with '.' or '-'";
  if (text.empty() || text.size() > max_bytes) return rule;
  if (text.front() == '.' || text.front() == '-') return rule;
  for (char c : text) {
    if (!isNameChar(c)) return rule;
  }
  return {};
}

/// A JSON number as an integer, or nullopt when it has a fraction or is not exact.
struct IntegerValue {
  bool negative = false;
  std::uint64_t magnitude = 0;
};

std::optional<IntegerValue> integerOf(const Json& v) {
  if (v.is_number_unsigned()) return IntegerValue{false, v.get<std::uint64_t>()};
  if (v.is_number_integer()) {
    const std::int64_t x = v.get<std::int64_t>();
    // Two's complement magnitude without overflow for INT64_MIN.
    return IntegerValue{x < 0, x < 0 ? ~static_cast<std::uint64_t>(x) + 1 : static_cast<std::uint64_t>(x)};
  }
  if (!v.is_number_float()) return std::nullopt;
  const double x = v.get<double>();
  if (!std::isfinite(x) || std::trunc(x) != x || std::abs(x) > kMaxExactInteger) return std::nullopt;
  return IntegerValue{x < 0, static_cast<std::uint64_t>(std::abs(x))};
}

}  // namespace

std::string formatNumber(double v) {
  std::array<char, 64> buf{};
  auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  if (ec != std::errc()) return "?";
  return std::string(buf.data(), end);
}

std::string childPath(const std::string& base, std::string_view key) {
  std::string out = base;
  out += '/';
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string childPath(const std::string& base, std::size_t index) {
  std::string out = base;
  out += '/';
  out += std::to_string(index);
  return out;
}

std::string describeValue(const Json& v) {
  if (v.is_number_float()) return formatNumber(v.get<double>());
  if (v.is_number_unsigned()) return std::to_string(v.get<std::uint64_t>());
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_null()) return "null";
  if (v.is_string()) return "a string";
  if (v.is_array()) return "an array";
  if (v.is_binary()) return "binary data";
  return "an object";
}

std::string quoteBytes(std::string_view bytes, std::size_t max_bytes) {
  std::string out = "\"";
  const std::size_t n = std::min(bytes.size(), max_bytes);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(bytes[i]);
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      out += static_cast<char>(c);
    } else {
      std::array<char, 8> hex{};
      std::snprintf(hex.data(), hex.size(), "\\x%02x", c);
      out += hex.data();
    }
  }
  out += '"';
  if (bytes.size() > n) out += " (" + std::to_string(bytes.size()) + " bytes)";
  return out;
}

std::string checkText(std::string_view text, TextRule rule) {
  switch (rule) {
    case TextRule::kAny:
      if (text.size() > kMaxAnyTextBytes)
        return "must be at most " + std::to_string(kMaxAnyTextBytes) + " bytes";
      return {};
    case TextRule::kName:
      return checkName(text, kMaxNameBytes);
    case TextRule::kFileName:
      return checkName(text, kMaxFileNameBytes);
    case TextRule::kToken: {
      const std::string rule_text =
          "must be 1-" + std::to_string(kMaxTokenBytes) + " printable ASCII characters without spaces";
      if (text.empty() || text.size() > kMaxTokenBytes) return rule_text;
      for (char c : text) {
        if (c <= 0x20 || c >= 0x7f) return rule_text;
      }
      return {};
    }
    case TextRule::kTimestamp: {
      Result<UnixMillis> t = parseTimestamp(text);
      return t ? std::string() : t.error().message;
    }
  }
  return "unknown text rule";
}

void Fields::fail(Error e) {
  if (!error_) error_ = std::move(e);
}

void Fields::rejectUnknown(std::initializer_list<std::string_view> known) {
  rejectUnknown(known.begin(), known.size());
}

void Fields::rejectUnknown(const std::string_view* known, std::size_t count) {
  if (error_) return;
  for (const auto& item : obj_.items()) {
    bool found = false;
    for (std::size_t i = 0; i < count && !found; ++i) found = known[i] == item.key();
    if (!found) {
      fail(makeError(ErrorCode::kUnknownField, pathOf(item.key()), "unknown field"));
      return;
    }
  }
}

const Json* Fields::get(std::string_view key, Presence presence) {
  if (error_) return nullptr;
  auto it = obj_.find(key);
  if (it == obj_.end() || (it->is_null() && presence == Presence::kOptional)) {
    if (presence == Presence::kRequired) {
      fail(makeError(ErrorCode::kMissingField, pathOf(key), "missing required field"));
    }
    return nullptr;
  }
  return &*it;
}

std::optional<std::string> Fields::readText(const Json* v, std::string_view key, TextRule rule) {
  if (!v) return std::nullopt;
  if (!v->is_string()) {
    fail(makeError(ErrorCode::kWrongType, pathOf(key), "expected a string, got " + describeValue(*v)));
    return std::nullopt;
  }
  std::string s = v->get<std::string>();
  if (std::string problem = checkText(s, rule); !problem.empty()) {
    fail(makeError(ErrorCode::kInvalidArgument, pathOf(key), quoteBytes(s) + " " + problem));
    return std::nullopt;
  }
  return s;
}

std::optional<std::string> Fields::optText(std::string_view key, TextRule rule) {
  return readText(get(key, Presence::kOptional), key, rule);
}

std::string Fields::text(std::string_view key, TextRule rule) {
  return readText(get(key, Presence::kRequired), key, rule).value_or(std::string());
}

bool Fields::boolean(std::string_view key, Presence presence, bool fallback) {
  const Json* v = get(key, presence);
  if (!v) return fallback;
  if (!v->is_boolean()) {
    fail(makeError(ErrorCode::kWrongType, pathOf(key), "expected true or false, got " + describeValue(*v)));
    return fallback;
  }
  return v->get<bool>();
}

std::uint64_t Fields::unsignedInt(std::string_view key, Presence presence, std::uint64_t fallback,
                                  std::uint64_t lo, std::uint64_t hi) {
  const Json* v = get(key, presence);
  if (!v) return fallback;
  std::optional<IntegerValue> x = integerOf(*v);
  if (!x) {
    fail(makeError(ErrorCode::kWrongType, pathOf(key), "expected an integer, got " + describeValue(*v)));
    return fallback;
  }
  if ((x->negative && x->magnitude != 0) || x->magnitude < lo || x->magnitude > hi) {
    fail(makeError(ErrorCode::kOutOfRange, pathOf(key),
                   describeValue(*v) + " is out of range; allowed [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]"));
    return fallback;
  }
  return x->magnitude;
}

std::int64_t Fields::signedInt(std::string_view key, Presence presence, std::int64_t fallback,
                               std::int64_t lo, std::int64_t hi) {
  const Json* v = get(key, presence);
  if (!v) return fallback;
  std::optional<IntegerValue> x = integerOf(*v);
  if (!x) {
    fail(makeError(ErrorCode::kWrongType, pathOf(key), "expected an integer, got " + describeValue(*v)));
    return fallback;
  }
  constexpr auto kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const bool representable = x->negative ? x->magnitude <= kMax + 1 : x->magnitude <= kMax;
  const std::int64_t value = !representable ? 0
                                            : (x->negative ? static_cast<std::int64_t>(~x->magnitude + 1)
                                                           : static_cast<std::int64_t>(x->magnitude));
  if (!representable || value < lo || value > hi) {
    fail(makeError(ErrorCode::kOutOfRange, pathOf(key),
                   describeValue(*v) + " is out of range; allowed [" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]"));
    return fallback;
  }
  return value;
}

double Fields::real(std::string_view key, Presence presence, double fallback, double lo, double hi) {
  const Json* v = get(key, presence);
  if (!v) return fallback;
  if (!v->is_number() || !std::isfinite(v->get<double>())) {
    fail(makeError(ErrorCode::kWrongType, pathOf(key), "expected a finite number, got " + describeValue(*v)));
    return fallback;
  }
  const double x = v->get<double>();
  if (x < lo || x > hi) {
    fail(makeError(
        ErrorCode::kOutOfRange, pathOf(key),
        formatNumber(x) + " is out of range; allowed [" + formatNumber(lo) + ", " + formatNumber(hi) + "]"));
    return fallback;
  }
  return x;
}

std::optional<double> Fields::optReal(std::string_view key, double lo, double hi) {
  if (!get(key, Presence::kOptional)) return std::nullopt;
  const double x = real(key, Presence::kOptional, 0.0, lo, hi);
  if (!ok()) return std::nullopt;
  return x;
}

std::optional<std::int64_t> Fields::optTimestamp(std::string_view key) {
  std::optional<std::string> s = optText(key, TextRule::kTimestamp);
  if (!s) return std::nullopt;
  return *parseTimestamp(*s);  // checkText has parsed it once already
}

std::int64_t Fields::timestamp(std::string_view key) {
  std::optional<std::string> s = readText(get(key, Presence::kRequired), key, TextRule::kTimestamp);
  if (!s) return 0;
  return *parseTimestamp(*s);
}

const Json* Fields::object(std::string_view key, Presence presence) {
  const Json* v = get(key, presence);
  if (v && !v->is_object()) {
    fail(makeError(ErrorCode::kWrongType, pathOf(key), "expected an object, got " + describeValue(*v)));
    return nullptr;
  }
  return v;
}

const Json* Fields::array(std::string_view key, Presence presence) {
  const Json* v = get(key, presence);
  if (v && !v->is_array()) {
    fail(makeError(ErrorCode::kWrongType, pathOf(key), "expected an array, got " + describeValue(*v)));
    return nullptr;
  }
  return v;
}

std::optional<Error> requireObject(const Json& v, const std::string& path) {
  if (v.is_object()) return std::nullopt;
  return makeError(ErrorCode::kWrongType, path, "expected an object, got " + describeValue(v));
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------------
// Timestamps. Civil-from-days through <chrono>'s calendar (C++20; GCC 12 has it, though not
// std::format or chrono::parse, hence the hand-written text form).

std::string formatTimestamp(UnixMillis t_ms) {
  using namespace std::chrono;
  const sys_time<milliseconds> t{milliseconds{t_ms}};
  const sys_days day = floor<days>(t);
  const year_month_day ymd{day};
  const hh_mm_ss<milliseconds> hms{t - day};
  std::array<char, 40> buf{};
  std::snprintf(buf.data(), buf.size(), "%04d-%02u-%02uT%02d:%02d:%02d.%03dZ", static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                static_cast<int>(hms.hours().count()), static_cast<int>(hms.minutes().count()),
                static_cast<int>(hms.seconds().count()), static_cast<int>(hms.subseconds().count()));
  return buf.data();
}

Result<UnixMillis> parseTimestamp(std::string_view s) {
  const Error bad{ErrorCode::kInvalidArgument,
                  detail::quoteBytes(s) +
                      " is not an ISO-8601 UTC time; write YYYY-MM-DDTHH:MM:SSZ or YYYY-MM-DDTHH:MM:SS.sssZ",
                  ""};
  // Fixed positions: 0123456789012345678
  //                  YYYY-MM-DDTHH:MM:SS
  if (s.size() < 20 || s.back() != 'Z') return bad;
  auto digits = [&](std::size_t pos, std::size_t n, int& out) {
    out = 0;
    for (std::size_t i = pos; i < pos + n; ++i) {
      if (s[i] < '0' || s[i] > '9') return false;
      out = out * 10 + (s[i] - '0');
    }
    return true;
  };
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, sec = 0;
  if (!digits(0, 4, y) || s[4] != '-' || !digits(5, 2, mo) || s[7] != '-' || !digits(8, 2, d) ||
      s[10] != 'T' || !digits(11, 2, h) || s[13] != ':' || !digits(14, 2, mi) || s[16] != ':' ||
      !digits(17, 2, sec)) {
    return bad;
  }
  int ms = 0;
  const std::string_view frac = s.substr(19, s.size() - 20);  // "" or ".123..."
  if (!frac.empty()) {
    if (frac.size() < 2 || frac.size() > 10 || frac[0] != '.') return bad;
    for (std::size_t i = 1; i < frac.size(); ++i) {
      if (frac[i] < '0' || frac[i] > '9') return bad;
      if (i <= 3) ms = ms * 10 + (frac[i] - '0');
    }
    for (std::size_t i = frac.size(); i <= 3; ++i) ms *= 10;  // ".5" is 500 ms; digits past ms are dropped
  }
  using namespace std::chrono;
  const year_month_day ymd{year{y}, month{static_cast<unsigned>(mo)}, day{static_cast<unsigned>(d)}};
  if (!ymd.ok() || h > 23 || mi > 59 || sec > 59) return bad;  // no leap seconds: UTC as POSIX time
  const sys_days day_start{ymd};
  const auto t = day_start + hours{h} + minutes{mi} + seconds{sec} + milliseconds{ms};
  return static_cast<UnixMillis>(duration_cast<milliseconds>(t.time_since_epoch()).count());
}

}  // namespace runout::proto
