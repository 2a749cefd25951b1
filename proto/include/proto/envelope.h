// The envelope: how one protocol message is laid out in frames. A message is a list of byte strings
// (one ZeroMQ multipart message, after the ROUTER's routing-id frame and a REQ client's empty delimiter
// frame, which the transport strips and re-adds; proto/ never sees a socket):
//
//   frame 0   the protocol signature, kProtocolSignature ("RUNOUT01": name and major version)
//   frame 1   one UTF-8 JSON object, the body (a request or a reply; see proto/messages.h)
//   frame 2.. optional binary frames (file chunks of a fetch reply)
//
// proto/PROTOCOL.md ("Framing") is the reference.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "shared/base/status.h"

namespace runout::proto {

/// Frame 0 of every message: "RUNOUT" plus the two-digit major protocol version.
inline constexpr std::string_view kProtocolSignature = "RUNOUT01";
/// The major protocol version in the signature (and in hello).
inline constexpr std::int64_t kProtocolVersion = 1;
/// Default limit on a whole message, all frames together [bytes]: 8 MiB, room for a 4 MiB fetch chunk.
inline constexpr std::size_t kDefaultMaxMessageBytes = std::size_t{8} << 20;
/// Deepest nesting of arrays and objects a body may have.
inline constexpr std::size_t kMaxJsonDepth = 64;

/// A multipart message: each element is one frame's bytes.
using Frames = std::vector<std::string>;

/// A decoded message: the JSON body (always an object) and the binary frames after it.
struct Envelope {
  nlohmann::json body = nlohmann::json::object();
  std::vector<std::string> binary;  ///< frames 2.., in order
};

/// The frames of one message. The body is written compactly; invalid UTF-8 in its strings (an engine
/// message, a file name) is replaced by U+FFFD rather than failing.
Frames encodeEnvelope(const nlohmann::json& body, std::vector<std::string> binary = {});

/// Checks a received message, in this order (the first failure is returned, path ""):
///   all frames together over max_message_bytes    -> limit_exceeded
///   no frames                                     -> bad_envelope
///   frame 0 "RUNOUTnn" with nn other than "01"    -> version_mismatch
///   frame 0 anything else                         -> bad_envelope
///   no frame 1                                    -> bad_envelope
///   frame 1 not JSON (or not UTF-8)               -> parse_error ("invalid JSON at byte N: ...")
///   nesting deeper than kMaxJsonDepth             -> limit_exceeded (path of the value)
///   a key twice in one object                     -> invalid_argument (path of the key)
///   a number beyond the double range (1e400)      -> wrong_type (path of the value)
///   frame 1 not an object                         -> wrong_type
Result<Envelope> decodeEnvelope(const Frames& frames,
                                std::size_t max_message_bytes = kDefaultMaxMessageBytes);

}  // namespace runout::proto
