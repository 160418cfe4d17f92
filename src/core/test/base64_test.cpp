#include "vtb/core/base64.hpp"

#include "vtb/core/error.hpp"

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

TEST(Base64, DecodeInvertsEncode) {
  std::vector<std::uint8_t> bytes;
  for (int n = 0; n < 70; ++n) {
    EXPECT_EQ(vtb::base64_decode(vtb::base64_encode(bytes)), bytes) << n << " bytes";
    bytes.push_back(static_cast<std::uint8_t>(n * 37 + 11));
  }
  const auto foobar = vtb::base64_decode("Zm9vYmE=");
  EXPECT_EQ(std::string(foobar.begin(), foobar.end()), "fooba");
}

TEST(Base64, DecodeRejectsBadText) {
  EXPECT_THROW((void)vtb::base64_decode("Zm9"), vtb::InputError);       // length
  EXPECT_THROW((void)vtb::base64_decode("Zm9v!mE="), vtb::InputError);  // character
  EXPECT_THROW((void)vtb::base64_decode("Zm==Zm9v"), vtb::InputError);  // padding inside
}

}  // namespace
