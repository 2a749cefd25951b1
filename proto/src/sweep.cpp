// Parameter sweeps: the cartesian product of a grid over a base config, every point validated by the
// ColumnConfig decoder itself (rather than a second copy of its rules), with the error moved onto the
// sweep request's path so the user sees which grid value, or which base value, is at fault.
#include <limits>
#include <utility>

#include "json_fields.h"
#include "proto/messages.h"

namespace runout::proto {
namespace {

using detail::makeError;

/// The key that is the other form of the same quantity, or "".
std::string_view alternativeOf(std::string_view key) {
  if (key == "R_i_m") return "R_i_over_d";
  if (key == "R_i_over_d") return "R_i_m";
  if (key == "H_i_m") return "alpha";
  if (key == "alpha") return "H_i_m";
  return {};
}

/// The key named by a one-token JSON path ("/mu_p" -> "mu_p", "/a~1b" -> "a/b"), or nullopt for "".
std::optional<std::string> topLevelKey(const std::string& path) {
  if (path.size() < 2 || path[0] != '/') return std::nullopt;
  std::string key;
  for (std::size_t i = 1; i < path.size(); ++i) {
    if (path[i] == '/') return std::nullopt;  // deeper than one level: not a config key
    if (path[i] == '~' && i + 1 < path.size()) {
      key += path[i + 1] == '1' ? '/' : '~';
      ++i;
    } else {
      key += path[i];
    }
  }
  return key;
}

}  // namespace

Result<std::vector<SweepPoint>> expandSweep(const Json& base, const SweepGrid& grid, std::size_t max_points) {
  if (std::optional<Error> e = detail::requireObject(base, "/base")) return *e;
  if (grid.empty()) {
    return makeError(ErrorCode::kInvalidArgument, "/grid",
                     "a sweep needs at least one axis, e.g. {\"mu_p\": [0.2, 0.4]}");
  }
  for (const auto& [key, values] : grid) {
    const std::string path = detail::childPath("/grid", key);
    if (key == "schema") {
      return makeError(ErrorCode::kInvalidArgument, path, "schema is not a parameter; give it in /base");
    }
    const std::string_view alt = alternativeOf(key);
    if (!alt.empty() && key < alt && grid.count(std::string(alt))) {
      return makeError(ErrorCode::kInvalidArgument, detail::childPath("/grid", alt),
                       "give exactly one of " + path + " and " + detail::childPath("/grid", alt) +
                           " as an axis, not both");
    }
    if (values.empty()) {
      return makeError(ErrorCode::kInvalidArgument, path, "an axis needs at least one value");
    }
  }

  // Number of points; a product past the size_t range is only "more than the limit".
  std::size_t count = 1;
  std::string shape;
  bool overflow = false;
  for (const auto& [key, values] : grid) {
    shape += (shape.empty() ? "" : " x ") + std::to_string(values.size());
    overflow = overflow || __builtin_mul_overflow(count, values.size(), &count);
  }
  if (overflow || count > max_points) {
    return makeError(ErrorCode::kLimitExceeded, "/grid",
                     "the grid has " +
                         (overflow ? "more than " + std::to_string(max_points) : std::to_string(count)) +
                         " points (" + shape + "); the limit is " + std::to_string(max_points));
  }

  // Repeated values, once the count bounds every axis (the pairwise check is quadratic in its length).
  for (const auto& [key, values] : grid) {
    const std::string path = detail::childPath("/grid", key);
    for (std::size_t j = 1; j < values.size(); ++j) {
      for (std::size_t i = 0; i < j; ++i) {
        if (values[i] == values[j]) {
          return makeError(ErrorCode::kInvalidArgument, detail::childPath(path, j),
                           "value repeats " + detail::childPath(path, i) + "; each point would run twice");
        }
      }
    }
  }

  // The base with every axis key and its alternative removed; each point puts its values back.
  Json stem = base;
  for (const auto& [key, values] : grid) {
    stem.erase(key);
    if (const std::string_view alt = alternativeOf(key); !alt.empty()) stem.erase(std::string(alt));
  }

  std::vector<SweepPoint> points;
  points.reserve(count);
  std::vector<std::size_t> digit(grid.size(), 0);  // index into each axis, last axis fastest
  for (std::size_t index = 0; index < count; ++index) {
    std::size_t rest = index;
    std::size_t a = grid.size();
    for (auto it = grid.rbegin(); it != grid.rend(); ++it) {
      --a;
      digit[a] = rest % it->second.size();
      rest /= it->second.size();
    }
    Json point = Json::object();
    Json doc = stem;
    a = 0;
    for (const auto& [key, values] : grid) {
      point[key] = values[digit[a]];
      doc[key] = values[digit[a]];
      ++a;
    }

    Result<ColumnConfig> config = decodeColumnConfig(detail::dumpSafe(doc));
    if (!config) {
      Error e = config.error();
      const std::optional<std::string> key = topLevelKey(e.path);
      auto axis = key ? grid.find(*key) : grid.end();
      if (axis != grid.end()) {
        const auto position = static_cast<std::size_t>(std::distance(grid.begin(), axis));
        e.path = e.code == ErrorCode::kUnknownField
                     ? detail::childPath("/grid", *key)
                     : detail::childPath(detail::childPath("/grid", *key), digit[position]);
      } else {
        e.path = "/base" + e.path;
      }
      e.message = "grid point " + std::to_string(index) + " " + detail::dumpSafe(point) + ": " + e.message;
      return e;
    }
    points.push_back(SweepPoint{index, std::move(point), std::move(*config)});
  }
  return points;
}

Result<std::vector<Json>> replicateSeeds(const Json& base, std::int64_t n) {
  if (n < 1 || static_cast<std::uint64_t>(n) > kMaxSweepPoints) {
    return makeError(ErrorCode::kOutOfRange, "/seeds",
                     std::to_string(n) + " replicates; allowed [1, " + std::to_string(kMaxSweepPoints) + "]");
  }
  std::uint64_t first = ColumnConfig{}.seed;
  if (base.is_object()) {
    if (auto it = base.find("seed"); it != base.end()) {
      // A parsed 40 is unsigned, a 40 built in code is a signed integer: both are fine when >= 0.
      if (!it->is_number_integer() || (!it->is_number_unsigned() && it->get<std::int64_t>() < 0)) {
        return makeError(
            ErrorCode::kWrongType, "/base/seed",
            "the base seed must be an unsigned integer for --seeds, not " + detail::dumpSafe(*it));
      }
      first = it->get<std::uint64_t>();
    }
  }
  const auto count = static_cast<std::uint64_t>(n);
  if (first > std::numeric_limits<std::uint64_t>::max() - (count - 1)) {
    return makeError(ErrorCode::kOutOfRange, "/seeds",
                     "base seed " + std::to_string(first) + " + " + std::to_string(count - 1) +
                         " passes 2^64 - 1; lower the base seed");
  }
  std::vector<Json> seeds;
  seeds.reserve(count);
  for (std::uint64_t k = 0; k < count; ++k) seeds.emplace_back(first + k);
  return seeds;
}

std::string replicateOf(const Json& point) {
  Json p = point;
  if (p.is_object()) p.erase("seed");
  return detail::dumpSafe(p);
}

}  // namespace runout::proto
