#include "vtb/core/base64.hpp"

#include <gtest/gtest.h>

#include <string_view>
#include <vector>

namespace {

std::string encode(std::string_view s) {
  const std::vector<std::uint8_t> bytes(s.begin(), s.end());
  return vtb::base64_encode(bytes);
}

TEST(Base64, Rfc4648TestVectors) {
  EXPECT_EQ(encode(""), "");
  EXPECT_EQ(encode("f"), "Zg==");
  EXPECT_EQ(encode("fo"), "Zm8=");
  EXPECT_EQ(encode("foo"), "Zm9v");
  EXPECT_EQ(encode("foob"), "Zm9vYg==");
  EXPECT_EQ(encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(encode("foobar"), "Zm9vYmFy");
}

TEST(Base64, HighBytes) {
  const std::vector<std::uint8_t> bytes{0xFF, 0xFE, 0x00};
  EXPECT_EQ(vtb::base64_encode(bytes), "//4A");
}

}  // namespace
