// JSON codec of ColumnConfig. The document is one flat object; docs/config.md is the user-facing
// description of every key, and this file must stay in step with it.
//
// Validation reports the first error only, in a fixed order so the same document always gets the same
// answer: document size, JSON syntax, top-level type, schema id, unknown and duplicate keys, required keys
// and their alternatives, then each value (type, then range) in the order of the struct, then the
// quantities derived from several fields (R_i / d, alpha, the grain-count estimate, the number of
// time-series samples). The recording fields come after max_grains; their times are checked against
// t_max_s, which is read before them.
#include "proto/column_config.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <set>
#include <string_view>
#include <vector>

#include "json_fields.h"

namespace runout::proto {
namespace {

// Shared with the message codecs (json_fields.h).
using detail::describeValue;
using detail::formatNumber;
using detail::makeError;

using Json = nlohmann::json;

constexpr std::size_t kMaxDocumentBytes = std::size_t{1} << 20;  // 1 MiB
constexpr std::string_view kSchemaId = "runout.column/1";
// Integers written as JSON floats (1e6) are accepted only while a double holds them exactly.
constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53
// Derived ratios (R_i_m / d_m, H_i_m / R_i_m) are compared with this relative slack so that the canonical
// form of a config decoded from R_i_over_d = 1000 still decodes (1000 * d / d can round above 1000).
constexpr double kDerivedSlack = 1e-12;
// Random packing fraction of monodisperse spheres, used for the sphere grain-count estimate.
constexpr double kSpherePacking = 0.6;

/// A closed, open or half-open interval of allowed values.
struct Interval {
  double lo;
  double hi;
  bool lo_open;
  bool hi_open;
};

constexpr Interval closedInterval(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Interval openLeft(double lo, double hi) { return {lo, hi, true, false}; }
constexpr Interval openInterval(double lo, double hi) { return {lo, hi, true, true}; }

/// A real-valued optional (or, for d_m, required) field stored directly in the struct.
struct RealField {
  std::string_view key;
  double ColumnConfig::*member;
  Interval range;
};

// Header order. R_i_m and H_i_m and their alternatives are handled apart: they are one-of pairs.
const std::array<RealField, 21> kRealFields = {{
    {"d_m", &ColumnConfig::d_m, openLeft(1e-6, 1.0)},
    {"kept_fraction", &ColumnConfig::kept_fraction, openLeft(0.0, 1.0)},
    {"regularity", &ColumnConfig::regularity, closedInterval(0.0, 1.0)},
    {"sphero_radius_rel", &ColumnConfig::sphero_radius_rel, openLeft(0.0, 0.25)},
    {"polydispersity", &ColumnConfig::polydispersity, closedInterval(0.0, 0.5)},
    {"density_kg_m3", &ColumnConfig::density_kg_m3, closedInterval(1.0, 1e5)},
    {"restitution", &ColumnConfig::restitution, openLeft(0.0, 1.0)},
    {"k_n_N_m", &ColumnConfig::k_n_N_m, openLeft(0.0, 1e12)},
    {"k_t_ratio", &ColumnConfig::k_t_ratio, closedInterval(0.0, 1.0)},
    {"mu_p", &ColumnConfig::mu_p, closedInterval(0.0, 2.0)},
    {"mu_w", &ColumnConfig::mu_w, closedInterval(0.0, 2.0)},
    {"mu_tube", &ColumnConfig::mu_tube, closedInterval(0.0, 2.0)},
    {"mu_roll", &ColumnConfig::mu_roll, closedInterval(0.0, 1.0)},
    {"dt_safety", &ColumnConfig::dt_safety, openLeft(0.0, 0.3)},
    {"skin_rel", &ColumnConfig::skin_rel, openLeft(0.0, 1.0)},
    {"stop_ke_fraction", &ColumnConfig::stop_ke_fraction, openLeft(0.0, 0.1)},
    {"stop_hold_s", &ColumnConfig::stop_hold_s, closedInterval(0.0, 10.0)},
    {"t_max_s", &ColumnConfig::t_max_s, openLeft(0.0, 1000.0)},
    {"settle_s", &ColumnConfig::settle_s, closedInterval(0.0, 10.0)},
    {"sleep_speed_rel", &ColumnConfig::sleep_speed_rel, closedInterval(0.0, 0.1)},
    {"sleep_hold_s", &ColumnConfig::sleep_hold_s, openLeft(0.0, 10.0)},
}};

constexpr Interval kRadiusRange = openLeft(0.0, 100.0);            // R_i_m [m]
constexpr Interval kRadiusRelRange = closedInterval(1.0, 1000.0);  // R_i / d
constexpr Interval kHeightRange = openLeft(0.0, 1000.0);           // H_i_m [m]
constexpr Interval kAlphaRange = openLeft(0.0, 100.0);             // H_i / R_i
constexpr std::int64_t kMaxGrainsLo = 1;
constexpr std::int64_t kMaxGrainsHi = 10'000'000;
constexpr std::int64_t kThreadsHi = 256;  // threads: [1, 256] or 0 = auto

// Recording and analysis (docs/config.md, "Recording and analysis").
constexpr Interval kSeriesIntervalRange = closedInterval(0.0, 10.0);  // series_interval_s [s]
constexpr double kMaxSeriesSamples = 1e6;                             // t_max_s / series_interval_s
constexpr std::size_t kMaxSnapshots = 1000;                           // snapshot_times_s entries
constexpr double kMaxGrainSnapshots = 2e8;  // grains x snapshots in results.h5: max_grains' default x 1000
constexpr double kNoTime = -1.0;            // contact_snapshot_s, correlation_t_s
constexpr Interval kRunoutBinRange = openLeft(0.0, 10.0);           // runout_bin_rel
constexpr Interval kRunoutThresholdRange = openInterval(0.0, 1.0);  // runout_threshold
constexpr Interval kBetaRange = closedInterval(0.0, 10.0);          // alpha_eff_beta

// The preset's values of the speed knobs (docs/config.md, "Presets"; measured in docs/speed-accuracy.md).
void applyPreset(ColumnConfig& c) {
  switch (c.preset) {
    case Preset::kDraft:
      c.dt_safety = 0.1;
      c.stop_ke_fraction = 1e-4;
      c.stop_hold_s = 0.02;
      c.series_interval_s = 0.01;
      break;
    case Preset::kStandard:
      c.dt_safety = 0.05;
      c.stop_ke_fraction = 1e-5;
      c.stop_hold_s = 0.05;
      c.series_interval_s = 0.005;
      break;
    case Preset::kReference:
      c.dt_safety = 0.025;
      c.stop_ke_fraction = 1e-6;
      c.stop_hold_s = 0.1;
      c.series_interval_s = 0.005;
      break;
  }
}

// Every key the schema knows, for unknown-key detection and suggestions.
const std::vector<std::string_view>& knownKeys() {
  static const std::vector<std::string_view> keys = [] {
    std::vector<std::string_view> k = {"schema",     "grain_model", "preset", "R_i_m",
                                       "R_i_over_d", "H_i_m",       "alpha"};
    for (const RealField& f : kRealFields) k.push_back(f.key);
    k.push_back("seed");
    k.push_back("max_grains");
    k.push_back("threads");
    k.push_back("contact_model");
    k.push_back("sphere_build");
    k.push_back("conventions");
    k.push_back("floor");
    for (std::string_view key :
         {"series_interval_s", "snapshot_times_s", "final_snapshot", "contact_snapshot_s", "correlation_t_s",
          "runout_bin_rel", "runout_threshold", "alpha_eff_beta", "results_h5"}) {
      k.push_back(key);
    }
    return k;
  }();
  return keys;
}

// Names users reach for that are too far from the real key for the edit distance to find.
struct Alias {
  std::string_view alias;
  std::string_view key;
};
constexpr std::array<Alias, 16> kAliases = {{
    {"e", "restitution"},
    {"cor", "restitution"},
    {"mu", "mu_p"},
    {"rho", "density_kg_m3"},
    {"kn", "k_n_N_m"},
    {"kt", "k_t_ratio"},
    {"d", "d_m"},
    {"R", "R_i_m"},
    {"H", "H_i_m"},
    {"dt", "dt_safety"},
    {"model", "grain_model"},
    {"shape", "grain_model"},
    {"snapshots", "snapshot_times_s"},
    {"beta", "alpha_eff_beta"},
    {"hdf5", "results_h5"},
    {"h5", "results_h5"},
}};

// ---------------------------------------------------------------------------------------------------
// Formatting

std::string describeInterval(const Interval& r) {
  return std::string(r.lo_open ? "(" : "[") + formatNumber(r.lo) + ", " + formatNumber(r.hi) +
         (r.hi_open ? ")" : "]");
}

bool inInterval(const Interval& r, double v, double slack = 0.0) {
  const double lo = r.lo - slack * std::abs(r.lo);
  const double hi = r.hi + slack * std::abs(r.hi);
  const bool above_lo = r.lo_open ? v > lo : v >= lo;
  const bool below_hi = r.hi_open ? v < hi : v <= hi;
  return above_lo && below_hi;
}

/// RFC 6901 path of a top-level key: "~" -> "~0", "/" -> "~1".
std::string pointerTo(std::string_view key) { return detail::childPath("", key); }

Error wrongType(std::string_view key, std::string_view expected, const Json& v) {
  return makeError(ErrorCode::kWrongType, pointerTo(key),
                   "expected " + std::string(expected) + ", got " + describeValue(v));
}

Error outOfRange(std::string_view key, const std::string& value, const std::string& allowed) {
  return makeError(ErrorCode::kOutOfRange, pointerTo(key), value + " is out of range; allowed " + allowed);
}

// ---------------------------------------------------------------------------------------------------
// Suggestions for unknown keys

/// Optimal-string-alignment distance: Levenshtein plus adjacent transpositions ("desnity").
std::size_t editDistance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size();
  const std::size_t m = b.size();
  std::vector<std::size_t> prev2(m + 1), prev(m + 1), cur(m + 1);
  for (std::size_t j = 0; j <= m; ++j) prev[j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        cur[j] = std::min(cur[j], prev2[j - 2] + 1);
      }
    }
    std::swap(prev2, prev);
    std::swap(prev, cur);
  }
  return prev[m];
}

std::optional<std::string_view> suggestKey(std::string_view unknown) {
  for (const Alias& a : kAliases) {
    if (a.alias == unknown) return a.key;
  }
  // A key typed without its unit or suffix: "density" -> density_kg_m3, "t_max" -> t_max_s.
  if (!unknown.empty()) {
    for (std::string_view known : knownKeys()) {
      if (known.size() > unknown.size() + 1 && known.starts_with(unknown) && known[unknown.size()] == '_') {
        return known;
      }
    }
  }
  // Far too long to be a typo of any key; also keeps the distance computation small.
  if (unknown.size() > 64) return std::nullopt;
  std::optional<std::string_view> best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (std::string_view known : knownKeys()) {
    const std::size_t allowed = std::clamp<std::size_t>((known.size() + 1) / 3, 1, 3);
    const std::size_t d = editDistance(unknown, known);
    if (d <= allowed && d < best_distance) {
      best = known;
      best_distance = d;
    }
  }
  return best;
}

// ---------------------------------------------------------------------------------------------------
// Value readers

Result<double> readReal(std::string_view key, const Json& v) {
  if (!v.is_number()) return wrongType(key, "a number", v);
  const double x = v.get<double>();
  if (!std::isfinite(x)) return wrongType(key, "a finite number", v);
  return x;
}

Result<double> readRealInRange(std::string_view key, const Json& v, const Interval& range) {
  Result<double> x = readReal(key, v);
  if (!x) return x;
  if (!inInterval(range, *x)) return outOfRange(key, formatNumber(*x), describeInterval(range));
  return x;
}

/// An integer-valued JSON number: an integer literal, or a float literal with no fraction that a double
/// holds exactly (so 1e6 works as max_grains). Returns the value as long double to carry the full uint64
/// and int64 ranges; the caller range-checks.
Result<long double> readInteger(std::string_view key, const Json& v) {
  if (v.is_number_unsigned()) return static_cast<long double>(v.get<std::uint64_t>());
  if (v.is_number_integer()) return static_cast<long double>(v.get<std::int64_t>());
  if (!v.is_number_float()) return wrongType(key, "an integer", v);
  const double x = v.get<double>();
  if (!std::isfinite(x) || std::trunc(x) != x) return wrongType(key, "an integer", v);
  if (std::abs(x) > kMaxExactInteger) {
    return makeError(ErrorCode::kWrongType, pointerTo(key),
                     "expected an integer, got " + formatNumber(x) +
                         "; write integers above 2^53 as plain digits, without a fraction or exponent");
  }
  return static_cast<long double>(x);
}

/// "[lo, hi]". Built by appending: GCC 12 at -O3 reports a false -Wrestrict on `"[" + std::to_string(x)`
/// (GCC bug 105329), which -Werror would turn into a build failure.
template <class Int>
std::string integerRange(Int lo, Int hi) {
  std::string out = "[";
  out += std::to_string(lo);
  out += ", ";
  out += std::to_string(hi);
  out += "]";
  return out;
}

/// A string naming one of `names` (allowed values in the error as "a" | "b"); returns its index.
Result<int> readChoice(std::string_view key, const Json& v, std::initializer_list<const char*> names) {
  std::string allowed;
  for (const char* n : names) allowed += std::string(allowed.empty() ? "" : " | ") + "\"" + n + "\"";
  if (!v.is_string()) return wrongType(key, "a string: " + allowed, v);
  const std::string name = v.get<std::string>();
  int k = 0;
  for (const char* n : names) {
    if (name == n) return k;
    ++k;
  }
  return outOfRange(key, "\"" + name + "\"", allowed);
}

Result<std::uint64_t> readSeed(std::string_view key, const Json& v) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  Result<long double> x = readInteger(key, v);
  if (!x) return x.error();
  if (*x < 0) {
    return outOfRange(key, describeValue(v),
                      integerRange<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()));
  }
  return static_cast<std::uint64_t>(*x);
}

Result<bool> readBool(std::string_view key, const Json& v) {
  if (!v.is_boolean()) return wrongType(key, "true or false", v);
  return v.get<bool>();
}

/// "-1 (none) or [0, t_max_s = 5]": the allowed values of an optional time after release.
std::string describeOptionalTime(double t_max_s) {
  return "-1 (none) or [0, " + formatNumber(t_max_s) + "] (t_max_s)";
}

/// A time after release that may be -1 (none): exactly -1, or in [0, t_max_s].
Result<double> readOptionalTime(std::string_view key, const Json& v, double t_max_s) {
  Result<double> x = readReal(key, v);
  if (!x) return x;
  if (*x == kNoTime) return x;
  if (!inInterval(closedInterval(0.0, t_max_s), *x)) {
    return outOfRange(key, formatNumber(*x), describeOptionalTime(t_max_s));
  }
  return x;
}

/// snapshot_times_s: an array of at most kMaxSnapshots numbers in [0, t_max_s], strictly increasing (so a
/// config names each snapshot once and its canonical form is the order the file stores them in).
Result<std::vector<double>> readSnapshotTimes(std::string_view key, const Json& v, double t_max_s) {
  if (!v.is_array()) return wrongType(key, "an array of numbers", v);
  if (v.size() > kMaxSnapshots) {
    return makeError(
        ErrorCode::kLimitExceeded, pointerTo(key),
        "has " + std::to_string(v.size()) + " entries; at most " + std::to_string(kMaxSnapshots));
  }
  std::vector<double> times;
  times.reserve(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::string path = detail::childPath(pointerTo(key), k);
    const Json& e = v[k];
    if (!e.is_number()) {
      return makeError(ErrorCode::kWrongType, path, "expected a number, got " + describeValue(e));
    }
    const double t = e.get<double>();
    if (!std::isfinite(t)) {
      return makeError(ErrorCode::kWrongType, path, "expected a finite number, got " + describeValue(e));
    }
    const Interval range = closedInterval(0.0, t_max_s);
    if (!inInterval(range, t)) {
      return makeError(
          ErrorCode::kOutOfRange, path,
          formatNumber(t) + " is out of range; allowed " + describeInterval(range) + " (t_max_s)");
    }
    if (!times.empty() && t <= times.back()) {
      return makeError(ErrorCode::kOutOfRange, path,
                       formatNumber(t) + " is not after the previous entry " + formatNumber(times.back()) +
                           "; give the times in strictly increasing order");
    }
    times.push_back(t);
  }
  return times;
}

Result<std::int64_t> readMaxGrains(std::string_view key, const Json& v) {
  Result<long double> x = readInteger(key, v);
  if (!x) return x.error();
  if (*x < kMaxGrainsLo || *x > kMaxGrainsHi) {
    return outOfRange(key, describeValue(v), integerRange(kMaxGrainsLo, kMaxGrainsHi));
  }
  return static_cast<std::int64_t>(*x);
}

Result<int> readThreads(std::string_view key, const Json& v) {
  Result<long double> x = readInteger(key, v);
  if (!x) return x.error();
  if (*x < 0 || *x > kThreadsHi) {
    return outOfRange(key, describeValue(v),
                      integerRange<std::int64_t>(0, kThreadsHi) + " (0 = every core the process may use)");
  }
  return static_cast<int>(*x);
}

// ---------------------------------------------------------------------------------------------------
// Structure

struct Parsed {
  Json doc;
  std::optional<std::string> duplicate_key;  // first top-level key given twice
};

Result<Parsed> parseDocument(const std::string& text) {
  if (text.size() > kMaxDocumentBytes) {
    return makeError(ErrorCode::kLimitExceeded, "",
                     "document is " + std::to_string(text.size()) + " bytes; the limit is " +
                         std::to_string(kMaxDocumentBytes) + " bytes (1 MiB)");
  }
  Parsed parsed;
  std::set<std::string> seen;
  std::optional<std::string> last_key;  // the top-level key whose value is being parsed
  // nlohmann keeps the last of two equal keys silently; a config with a key twice is almost certainly a
  // mistake, so the parser callback notes it (depth 1 = a key of the top-level object).
  auto callback = [&](int depth, Json::parse_event_t event, Json& value) {
    if (event == Json::parse_event_t::key && depth == 1) {
      std::string key = value.get<std::string>();
      if (!seen.insert(key).second && !parsed.duplicate_key) parsed.duplicate_key = key;
      last_key = std::move(key);
    }
    return true;
  };
  try {
    parsed.doc = Json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const Json::parse_error& e) {
    // e.byte is 1-based: the position of the last byte read when the error was found.
    std::string what = e.what();
    const std::size_t colon = what.find(": ");
    const std::string detail = colon == std::string::npos ? what : what.substr(colon + 2);
    return makeError(ErrorCode::kParseError, "",
                     "invalid JSON at byte " + std::to_string(e.byte) + ": " + detail);
  } catch (const Json::out_of_range& e) {
    // A number literal beyond the double range (1e400): valid JSON grammar, but no finite number.
    if (last_key) {
      return makeError(ErrorCode::kWrongType, pointerTo(*last_key),
                       "expected a finite number, got a number literal beyond the double range");
    }
    return makeError(ErrorCode::kParseError, "", std::string("invalid JSON: ") + e.what());
  } catch (const Json::exception& e) {
    return makeError(ErrorCode::kParseError, "", std::string("invalid JSON: ") + e.what());
  }
  return parsed;
}

/// The value at `key`, or null when absent.
const Json* member(const Json& obj, std::string_view key) {
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

/// Exactly one of two alternative keys. Returns which one is given (first or second) and its value.
struct OneOf {
  bool first = true;
  const Json* value = nullptr;
};

Result<OneOf> requireOneOf(const Json& obj, std::string_view a, std::string_view b, std::string_view what) {
  const Json* va = member(obj, a);
  const Json* vb = member(obj, b);
  if (va && vb) {
    return makeError(ErrorCode::kInvalidArgument, pointerTo(b),
                     "give exactly one of " + pointerTo(a) + " and " + pointerTo(b) + " for the " +
                         std::string(what) + ", not both");
  }
  if (!va && !vb) {
    return makeError(ErrorCode::kMissingField, pointerTo(a),
                     "missing field; give exactly one of " + pointerTo(a) + " or " + pointerTo(b) +
                         " for the " + std::string(what));
  }
  return OneOf{va != nullptr, va ? va : vb};
}

Error missing(std::string_view key, std::string_view what) {
  return makeError(ErrorCode::kMissingField, pointerTo(key),
                   "missing required field (" + std::string(what) + ")");
}

}  // namespace

Result<ColumnConfig> decodeColumnConfig(const std::string& json_text) {
  Result<Parsed> parsed = parseDocument(json_text);
  if (!parsed) return parsed.error();
  const Json& doc = parsed->doc;
  if (!doc.is_object()) {
    return makeError(ErrorCode::kWrongType, "",
                     "expected a JSON object at the top level, got " + describeValue(doc));
  }

  // Schema id first: a document of another schema version would otherwise get misleading key errors.
  if (const Json* schema = member(doc, "schema")) {
    if (!schema->is_string()) return wrongType("schema", "a string", *schema);
    if (schema->get<std::string>() != kSchemaId) {
      return makeError(ErrorCode::kInvalidArgument, "/schema",
                       "unsupported schema \"" + schema->get<std::string>() + "\"; this version reads \"" +
                           std::string(kSchemaId) + "\"");
    }
  }

  const std::vector<std::string_view>& known = knownKeys();
  for (const auto& [key, value] : doc.items()) {
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string message = "unknown field";
    if (std::optional<std::string_view> s = suggestKey(key))
      message += "; did you mean " + std::string(*s) + "?";
    return makeError(ErrorCode::kUnknownField, pointerTo(key), std::move(message));
  }
  if (parsed->duplicate_key) {
    return makeError(ErrorCode::kInvalidArgument, pointerTo(*parsed->duplicate_key),
                     "field given more than once; give each field once");
  }

  // Required keys and the one-of pairs, before any value is looked at.
  const Json* grain_model = member(doc, "grain_model");
  if (!grain_model) return missing("grain_model", "\"voronoi\" or \"sphere\"");
  if (!member(doc, "d_m")) return missing("d_m", "grain size [m]");
  Result<OneOf> radius = requireOneOf(doc, "R_i_m", "R_i_over_d", "column radius");
  if (!radius) return radius.error();
  Result<OneOf> height = requireOneOf(doc, "H_i_m", "alpha", "column height");
  if (!height) return height.error();

  ColumnConfig config;
  if (!grain_model->is_string()) return wrongType("grain_model", "a string", *grain_model);
  const std::string model = grain_model->get<std::string>();
  if (model == "voronoi") {
    config.grain_model = GrainModel::kVoronoi;
  } else if (model == "sphere") {
    config.grain_model = GrainModel::kSphere;
  } else {
    return makeError(ErrorCode::kOutOfRange, "/grain_model",
                     "\"" + model + "\" is out of range; allowed \"voronoi\" | \"sphere\"");
  }

  if (const Json* v = member(doc, "contact_model")) {
    if (!v->is_string()) return wrongType("contact_model", "a string", *v);
    const std::string name = v->get<std::string>();
    if (name == "feature_sum") {
      config.contact_model = ContactModel::kFeatureSum;
    } else if (name == "patch") {
      config.contact_model = ContactModel::kPatch;
    } else {
      return makeError(ErrorCode::kOutOfRange, "/contact_model",
                       "\"" + name + "\" is out of range; allowed \"feature_sum\" | \"patch\"");
    }
  }

  // The preset first: it sets the defaults that the fields below may override.
  if (const Json* v = member(doc, "preset")) {
    if (!v->is_string()) return wrongType("preset", "a string", *v);
    const std::string name = v->get<std::string>();
    if (name == "draft") {
      config.preset = Preset::kDraft;
    } else if (name == "standard") {
      config.preset = Preset::kStandard;
    } else if (name == "reference") {
      config.preset = Preset::kReference;
    } else {
      return makeError(ErrorCode::kOutOfRange, "/preset",
                       "\"" + name + "\" is out of range; allowed \"draft\" | \"standard\" | \"reference\"");
    }
    applyPreset(config);
  }

  for (const RealField& f : kRealFields) {
    const Json* v = member(doc, f.key);
    if (!v) continue;
    Result<double> x = readRealInRange(f.key, *v, f.range);
    if (!x) return x.error();
    config.*f.member = *x;
  }
  if (const Json* v = member(doc, "seed")) {
    Result<std::uint64_t> seed = readSeed("seed", *v);
    if (!seed) return seed.error();
    config.seed = *seed;
  }
  if (const Json* v = member(doc, "max_grains")) {
    Result<std::int64_t> max_grains = readMaxGrains("max_grains", *v);
    if (!max_grains) return max_grains.error();
    config.max_grains = *max_grains;
  }
  if (const Json* v = member(doc, "threads")) {
    Result<int> threads = readThreads("threads", *v);
    if (!threads) return threads.error();
    config.threads = *threads;
  }
  if (const Json* v = member(doc, "sphere_build")) {
    Result<int> k = readChoice("sphere_build", *v, {"poured", "lattice"});
    if (!k) return k.error();
    config.sphere_build = *k == 0 ? SphereBuild::kPoured : SphereBuild::kLattice;
  }
  if (const Json* v = member(doc, "conventions")) {
    Result<int> k = readChoice("conventions", *v, {"runout", "mechsys"});
    if (!k) return k.error();
    config.conventions = *k == 0 ? Conventions::kRunout : Conventions::kMechsys;
  }
  if (const Json* v = member(doc, "floor")) {
    Result<int> k = readChoice("floor", *v, {"flat", "rough"});
    if (!k) return k.error();
    config.floor = *k == 0 ? Floor::kFlat : Floor::kRough;
  }
  // The MechSys conventions are rules for a sum of feature springs (damping per spring, history per
  // spring); the patch law has no such springs, so the pair would silently run the patch law's own
  // damping. Refused rather than ignored: a study asking for both would get numbers that are neither.
  if (config.conventions == Conventions::kMechsys && config.contact_model == ContactModel::kPatch &&
      config.grain_model == GrainModel::kVoronoi) {
    return makeError(ErrorCode::kOutOfRange, "/conventions",
                     "\"mechsys\" applies to contact_model \"feature_sum\" (MechSys sums a spring per "
                     "touching feature pair); allowed with \"patch\": \"runout\"");
  }

  // Recording and analysis, in the order of the struct; t_max_s is known by now.
  if (const Json* v = member(doc, "series_interval_s")) {
    Result<double> x = readRealInRange("series_interval_s", *v, kSeriesIntervalRange);
    if (!x) return x.error();
    config.series_interval_s = *x;
  }
  if (const Json* v = member(doc, "snapshot_times_s")) {
    Result<std::vector<double>> times = readSnapshotTimes("snapshot_times_s", *v, config.t_max_s);
    if (!times) return times.error();
    config.snapshot_times_s = std::move(*times);
  }
  if (const Json* v = member(doc, "final_snapshot")) {
    Result<bool> b = readBool("final_snapshot", *v);
    if (!b) return b.error();
    config.final_snapshot = *b;
  }
  if (const Json* v = member(doc, "contact_snapshot_s")) {
    Result<double> x = readOptionalTime("contact_snapshot_s", *v, config.t_max_s);
    if (!x) return x.error();
    config.contact_snapshot_s = *x;
  }
  if (const Json* v = member(doc, "correlation_t_s")) {
    Result<double> x = readOptionalTime("correlation_t_s", *v, config.t_max_s);
    if (!x) return x.error();
    config.correlation_t_s = *x;
  }
  if (const Json* v = member(doc, "runout_bin_rel")) {
    Result<double> x = readRealInRange("runout_bin_rel", *v, kRunoutBinRange);
    if (!x) return x.error();
    config.runout_bin_rel = *x;
  }
  if (const Json* v = member(doc, "runout_threshold")) {
    Result<double> x = readRealInRange("runout_threshold", *v, kRunoutThresholdRange);
    if (!x) return x.error();
    config.runout_threshold = *x;
  }
  if (const Json* v = member(doc, "alpha_eff_beta")) {
    Result<double> x = readRealInRange("alpha_eff_beta", *v, kBetaRange);
    if (!x) return x.error();
    config.alpha_eff_beta = *x;
  }
  if (const Json* v = member(doc, "results_h5")) {
    Result<bool> b = readBool("results_h5", *v);
    if (!b) return b.error();
    config.results_h5 = *b;
  }

  // Column radius: either form is range-checked on its own and on the derived other form.
  if (radius->first) {
    Result<double> r = readRealInRange("R_i_m", *radius->value, kRadiusRange);
    if (!r) return r.error();
    const double rel = *r / config.d_m;
    if (!inInterval(kRadiusRelRange, rel, kDerivedSlack)) {
      return outOfRange("R_i_m", "R_i_m / d_m = " + formatNumber(rel), describeInterval(kRadiusRelRange));
    }
    config.R_i_m = *r;
  } else {
    Result<double> rel = readRealInRange("R_i_over_d", *radius->value, kRadiusRelRange);
    if (!rel) return rel.error();
    const double r = *rel * config.d_m;
    if (!inInterval(kRadiusRange, r, kDerivedSlack)) {
      return outOfRange("R_i_over_d", "R_i_over_d * d_m = " + formatNumber(r) + " m",
                        describeInterval(kRadiusRange) + " m");
    }
    config.R_i_m = r;
  }

  // Column height, the same way; alpha = H_i / R_i is the aspect ratio.
  if (height->first) {
    Result<double> h = readRealInRange("H_i_m", *height->value, kHeightRange);
    if (!h) return h.error();
    const double alpha = *h / config.R_i_m;
    if (!inInterval(kAlphaRange, alpha, kDerivedSlack)) {
      return outOfRange("H_i_m", "H_i_m / R_i_m = " + formatNumber(alpha), describeInterval(kAlphaRange));
    }
    config.H_i_m = *h;
  } else {
    Result<double> alpha = readRealInRange("alpha", *height->value, kAlphaRange);
    if (!alpha) return alpha.error();
    const double h = *alpha * config.R_i_m;
    if (!inInterval(kHeightRange, h, kDerivedSlack)) {
      return outOfRange("alpha", "alpha * R_i_m = " + formatNumber(h) + " m",
                        describeInterval(kHeightRange) + " m");
    }
    config.H_i_m = h;
  }
  // A column lower than one grain holds no complete layer: spheres get no lattice site at all, Voronoi
  // cells are slivers of the prism. Refused (the extremes matrix, tests/extremes).
  // Spheres: the first lattice layer sits at 0.51 d_max and a sphere must fit below H_i, so their
  // minimum is 1.03 d_max (lattice spacing 1.02 d_max plus the jitter), d_max = d (1 + p / 2).
  const double min_height = config.grain_model == GrainModel::kSphere
                                ? 1.03 * config.d_m * (1.0 + 0.5 * config.polydispersity)
                                : config.d_m;
  if (config.H_i_m < min_height * (1.0 - kDerivedSlack)) {
    const double alpha_min = min_height / config.R_i_m;
    return height->first
               ? outOfRange("H_i_m", "H_i_m = " + formatNumber(config.H_i_m) + " m is lower than one grain",
                            "[" + formatNumber(min_height) + ", 1000] m")
               : outOfRange("alpha",
                            "alpha * R_i_m = " + formatNumber(config.H_i_m) +
                                " m is lower than one grain (d_m = " + formatNumber(config.d_m) + " m)",
                            "[" + formatNumber(alpha_min) + ", 100] (H_i at least " +
                                formatNumber(min_height) + " m)");
  }

  const double estimate = estimatedGrains(config);
  if (estimate > static_cast<double>(config.max_grains)) {
    const std::string count =
        estimate < 1e15 ? std::to_string(std::llround(estimate)) : formatNumber(estimate);
    return makeError(ErrorCode::kLimitExceeded, "/max_grains",
                     "the scene is estimated at " + count + " grains, above max_grains = " +
                         std::to_string(config.max_grains) + "; raise /max_grains (at most " +
                         std::to_string(kMaxGrainsHi) + ") or make the column smaller or d_m larger");
  }

  // Time-series length: the series is kept in memory until the run ends.
  if (config.series_interval_s > 0.0) {
    const double samples = config.t_max_s / config.series_interval_s;
    if (samples > kMaxSeriesSamples) {
      return makeError(ErrorCode::kLimitExceeded, "/series_interval_s",
                       "t_max_s / series_interval_s = " + formatNumber(samples) +
                           " samples, above the limit of " + formatNumber(kMaxSeriesSamples) +
                           "; raise /series_interval_s or lower /t_max_s");
    }
  }
  // Output size: every snapshot holds every grain, so grains x snapshots bounds results.h5 (a 10^7-grain
  // scene with 1000 snapshots was accepted before and would have filled the disk).
  if (config.results_h5) {
    const double snapshots = static_cast<double>(config.snapshot_times_s.size()) +
                             (config.final_snapshot ? 1.0 : 0.0) +
                             (config.contact_snapshot_s >= 0.0 ? 1.0 : 0.0);
    const double grain_snapshots = estimate * snapshots;
    if (grain_snapshots > kMaxGrainSnapshots) {
      return makeError(ErrorCode::kLimitExceeded, "/snapshot_times_s",
                       "about " + formatNumber(std::round(estimate)) + " grains x " +
                           formatNumber(snapshots) + " snapshots = " + formatNumber(grain_snapshots) +
                           " grain-snapshots, above the limit of " + formatNumber(kMaxGrainSnapshots) +
                           "; ask for fewer /snapshot_times_s, a smaller scene, or /results_h5 false");
    }
  }
  return config;
}

double estimatedGrains(const ColumnConfig& config) {
  // Grain-count estimate from the column volume: a Voronoi lattice has one cell per d^3, of which
  // kept_fraction survive; spheres fill about 0.6 of the volume, each pi d^3 / 6.
  const double volume = std::numbers::pi * config.R_i_m * config.R_i_m * config.H_i_m;
  const double d3 = config.d_m * config.d_m * config.d_m;
  return config.grain_model == GrainModel::kVoronoi ? config.kept_fraction * volume / d3
                                                    : kSpherePacking * volume / (std::numbers::pi * d3 / 6.0);
}

const char* sphereBuildName(SphereBuild b) { return b == SphereBuild::kLattice ? "lattice" : "poured"; }
const char* conventionsName(Conventions c) { return c == Conventions::kMechsys ? "mechsys" : "runout"; }
const char* floorName(Floor f) { return f == Floor::kRough ? "rough" : "flat"; }

const char* presetName(Preset preset) {
  switch (preset) {
    case Preset::kDraft:
      return "draft";
    case Preset::kStandard:
      return "standard";
    case Preset::kReference:
      return "reference";
  }
  return "standard";
}

std::string encodeColumnConfig(const ColumnConfig& config) {
  Json j = Json::object();  // std::map underneath: keys come out sorted
  j["schema"] = kSchemaId;
  j["grain_model"] = config.grain_model == GrainModel::kVoronoi ? "voronoi" : "sphere";
  j["preset"] = presetName(config.preset);
  j["R_i_m"] = config.R_i_m;
  j["H_i_m"] = config.H_i_m;
  for (const RealField& f : kRealFields) j[std::string(f.key)] = config.*f.member;
  j["seed"] = config.seed;
  j["max_grains"] = config.max_grains;
  if (config.threads != 1)
    j["threads"] = config.threads;  // 1 (the default) keeps older encodings as they were
  if (config.contact_model == ContactModel::kPatch) j["contact_model"] = "patch";  // likewise feature_sum
  // The sphere build changed the physics of every sphere config (the default is now poured), so a sphere
  // config always names it and no older sphere key matches; Voronoi keys are unchanged. The conventions are
  // named when not the default, which keeps every older encoding as it was.
  if (config.grain_model == GrainModel::kSphere) j["sphere_build"] = sphereBuildName(config.sphere_build);
  if (config.conventions != Conventions::kRunout) j["conventions"] = conventionsName(config.conventions);
  if (config.floor != Floor::kFlat) j["floor"] = floorName(config.floor);  // flat keeps older encodings
  j["series_interval_s"] = config.series_interval_s;
  j["snapshot_times_s"] = config.snapshot_times_s;
  j["final_snapshot"] = config.final_snapshot;
  j["contact_snapshot_s"] = config.contact_snapshot_s;
  j["correlation_t_s"] = config.correlation_t_s;
  j["runout_bin_rel"] = config.runout_bin_rel;
  j["runout_threshold"] = config.runout_threshold;
  j["alpha_eff_beta"] = config.alpha_eff_beta;
  j["results_h5"] = config.results_h5;
  return j.dump();
}

}  // namespace runout::proto
