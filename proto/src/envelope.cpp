// Framing and the JSON body parse. The parse tracks the JSON path of the value being read (a stack of
// open objects and arrays) so that a duplicate key, a too-deep nesting or an overflowing number is
// reported where it is. nlohmann keeps the last of two equal keys silently; a message with a key twice
// is almost certainly a mistake (or an attempt to smuggle a second value past a validator), so it is an
// error here rather than a guess.
#include "proto/envelope.h"

#include <optional>
#include <set>
#include <utility>

#include "json_fields.h"

namespace runout::proto {
namespace {

using detail::Json;
using detail::makeError;

/// Thrown from the parser callback to stop the parse with an error.
struct ParseStop {
  Error error;
};

/// One open container during the parse.
struct Open {
  bool is_array = false;
  std::size_t index = 0;  // arrays: index of the element being read
  std::string key;        // objects: the key whose value is being read
  bool has_key = false;
  std::set<std::string> keys;  // objects: keys seen so far
};

class PathTracker {
 public:
  /// The JSON path of the value being read.
  std::string path() const {
    std::string out;
    for (const Open& o : stack_) {
      if (o.is_array) {
        out = detail::childPath(out, o.index);
      } else if (o.has_key) {
        out = detail::childPath(out, o.key);
      }
    }
    return out;
  }

  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        if (stack_.size() >= kMaxJsonDepth) {
          throw ParseStop{makeError(ErrorCode::kLimitExceeded, path(),
                                    "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels")};
        }
        stack_.push_back(Open{event == Json::parse_event_t::array_start, 0, {}, false, {}});
        break;
      case Json::parse_event_t::key: {
        Open& top = stack_.back();
        top.key = parsed.get<std::string>();
        top.has_key = true;
        if (!top.keys.insert(top.key).second) {
          throw ParseStop{makeError(ErrorCode::kInvalidArgument, path(),
                                    "field given more than once; give each field once")};
        }
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        stack_.pop_back();
        elementDone();
        break;
      case Json::parse_event_t::value:
        elementDone();
        break;
    }
    return true;
  }

 private:
  void elementDone() {
    if (!stack_.empty() && stack_.back().is_array) ++stack_.back().index;
  }

  std::vector<Open> stack_;
};

Result<Json> parseBody(const std::string& text) {
  PathTracker tracker;
  // nlohmann copies the callback; this one holds the tracker by reference, so its path survives a throw.
  auto callback = [&tracker](int depth, Json::parse_event_t event, Json& parsed) {
    return tracker(depth, event, parsed);
  };
  try {
    return Json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const ParseStop& stop) {
    return stop.error;
  } catch (const Json::parse_error& e) {
    // e.byte is 1-based: the position of the last byte read when the error was found.
    const std::string what = e.what();
    const std::size_t colon = what.find(": ");
    const std::string detail = colon == std::string::npos ? what : what.substr(colon + 2);
    return makeError(ErrorCode::kParseError, "",
                     "invalid JSON at byte " + std::to_string(e.byte) + ": " + detail);
  } catch (const Json::out_of_range&) {
    // A number literal beyond the double range (1e400): valid JSON grammar, but no finite number.
    return makeError(ErrorCode::kWrongType, tracker.path(),
                     "expected a finite number, got a number literal beyond the double range");
  } catch (const Json::exception& e) {
    return makeError(ErrorCode::kParseError, "", std::string("invalid JSON: ") + e.what());
  }
}

/// "RUNOUT" + two digits.
bool looksLikeSignature(std::string_view s) {
  constexpr std::string_view kStem = kProtocolSignature.substr(0, kProtocolSignature.size() - 2);
  return s.size() == kProtocolSignature.size() && s.starts_with(kStem) && s[s.size() - 2] >= '0' &&
         s[s.size() - 2] <= '9' && s[s.size() - 1] >= '0' && s[s.size() - 1] <= '9';
}

}  // namespace

Frames encodeEnvelope(const Json& body, std::vector<std::string> binary) {
  Frames frames;
  frames.reserve(2 + binary.size());
  frames.emplace_back(kProtocolSignature);
  frames.push_back(detail::dumpSafe(body));
  for (std::string& b : binary) frames.push_back(std::move(b));
  return frames;
}

Result<Envelope> decodeEnvelope(const Frames& frames, std::size_t max_message_bytes) {
  std::size_t total = 0;
  for (const std::string& f : frames) total += f.size();
  if (total > max_message_bytes) {
    return makeError(ErrorCode::kLimitExceeded, "",
                     "message is " + std::to_string(total) + " bytes; the limit is " +
                         std::to_string(max_message_bytes) + " bytes");
  }
  if (frames.empty()) {
    return makeError(
        ErrorCode::kBadEnvelope, "",
        "empty message; frame 0 must be the protocol signature " + std::string(kProtocolSignature));
  }
  if (frames[0] != kProtocolSignature) {
    if (looksLikeSignature(frames[0])) {
      return makeError(
          ErrorCode::kVersionMismatch, "",
          "peer speaks protocol " + frames[0] + "; this side speaks " + std::string(kProtocolSignature));
    }
    return makeError(ErrorCode::kBadEnvelope, "",
                     "frame 0 is " + detail::quoteBytes(frames[0]) + ", not the protocol signature " +
                         std::string(kProtocolSignature));
  }
  if (frames.size() < 2) {
    return makeError(ErrorCode::kBadEnvelope, "", "no JSON frame; frame 1 must be the JSON body");
  }
  Result<Json> body = parseBody(frames[1]);
  if (!body) return body.error();
  if (std::optional<Error> e = detail::requireObject(*body, "")) {
    e->message += " as the message body";
    return *e;
  }
  Envelope env;
  env.body = std::move(*body);
  env.binary.assign(frames.begin() + 2, frames.end());
  return env;
}

}  // namespace runout::proto
