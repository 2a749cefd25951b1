// Lower-case hexadecimal text of bytes: the one encoder for digests, secrets and ids (it was written out
// six times in server and client, each with its own lookup table).
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

namespace runout {

/// `bytes` as 2 x bytes.size() lower-case hex digits, high nibble first ("\x01\xab" -> "01ab").
std::string toHex(std::span<const unsigned char> bytes);

/// The same for the bytes of a string (a ZeroMQ routing id, a raw digest held in a std::string).
std::string toHex(std::string_view bytes);

}  // namespace runout
