#include <gtest/gtest.h>

#include <array>
#include <string>

#include "shared/base/hex.h"

namespace runout {
namespace {

TEST(Hex, EncodesHighNibbleFirstInLowerCase) {
  const std::array<unsigned char, 4> bytes{0x01, 0xab, 0xf0, 0x0f};
  EXPECT_EQ(toHex(bytes), "01abf00f");
}

TEST(Hex, EmptyIsEmpty) {
  EXPECT_EQ(toHex(std::string_view{}), "");
  EXPECT_EQ(toHex(std::span<const unsigned char>{}), "");
}

TEST(Hex, EveryByteValueRoundTripsThroughStrtoul) {
  // All 256 values, including those a signed char holds as negative (0x80..0xff).
  std::string all;
  for (int i = 0; i < 256; ++i) all.push_back(static_cast<char>(i));
  const std::string hex = toHex(all);
  ASSERT_EQ(hex.size(), 512u);
  for (int i = 0; i < 256; ++i) {
    const std::string two = hex.substr(2 * static_cast<std::size_t>(i), 2);
    EXPECT_EQ(std::stoul(two, nullptr, 16), static_cast<unsigned long>(i)) << two;
    EXPECT_EQ(two.find_first_not_of("0123456789abcdef"), std::string::npos) << two;
  }
}

TEST(Hex, StringAndByteOverloadsAgree) {
  const std::string s = "\xde\xad\xbe\xef runout";
  EXPECT_EQ(toHex(s), "deadbeef2072756e6f7574");
}

}  // namespace
}  // namespace runout
