#include "shared/base/hex.h"

namespace runout {

std::string toHex(std::span<const unsigned char> bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * bytes.size());
  for (unsigned char b : bytes) {
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}

std::string toHex(std::string_view bytes) {
  // unsigned char view of the same storage: a plain char may be signed, and b >> 4 of a negative char
  // would index before the table.
  return toHex(
      std::span<const unsigned char>(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size()));
}

}  // namespace runout
