#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "vtb/record/json_text.hpp"

namespace vtb::record::json_text {
namespace {

std::string via_write_float(float value) {
  char buffer[kMaxFloatChars];
  return {buffer, write_float(buffer, value)};
}

std::string via_to_chars(float value) {
  char buffer[64];
  return {buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr};
}

TEST(JsonText, WriteFloatWritesWhatToCharsWrites) {
  const std::vector<float> special{0.0F,     -0.0F,   1.0F,    -1.0F,   0.1F,    1e-7F,   1e7F,    1e8F,    123456789.0F,
                                   1e-4F,    1e-5F,   0.001F,  30.0F,   81.9F,   1.5707964F, 3.3333333F,
                                   std::numeric_limits<float>::min(), std::numeric_limits<float>::denorm_min(),
                                   std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest(),
                                   std::numeric_limits<float>::epsilon(), 1e10F, 1.5e-40F, 16777216.0F, 9.999999e-5F};
  for (float value : special) EXPECT_EQ(via_write_float(value), via_to_chars(value)) << via_to_chars(value);
  // A sweep over the whole float range (every 4093rd bit pattern, both signs): the text is the
  // same as std::to_chars', so it reads back to the same bits.
  int compared = 0;
  for (std::uint64_t bits = 0; bits <= 0xFFFFFFFFULL; bits += 4093) {
    const auto value = std::bit_cast<float>(static_cast<std::uint32_t>(bits));
    if (!std::isfinite(value)) continue;
    const std::string text = via_write_float(value);
    ASSERT_EQ(text, via_to_chars(value)) << "bits 0x" << std::hex << bits;
    float back = 0.0F;
    std::from_chars(text.data(), text.data() + text.size(), back);
    ASSERT_EQ(std::bit_cast<std::uint32_t>(back), static_cast<std::uint32_t>(bits));
    ++compared;
  }
  EXPECT_GT(compared, 1'000'000);
  EXPECT_EQ(via_write_float(std::numeric_limits<float>::infinity()), "null");
  EXPECT_EQ(via_write_float(-std::numeric_limits<float>::infinity()), "null");
  EXPECT_EQ(via_write_float(std::numeric_limits<float>::quiet_NaN()), "null");
}

TEST(JsonText, WriteUintAndArrays) {
  for (std::uint32_t value : {0U, 7U, 10U, 99U, 100U, 12345U, 999999999U, 1000000000U, 4294967295U}) {
    char buffer[16];
    EXPECT_EQ(std::string(buffer, write_uint(buffer, value)), std::to_string(value));
  }
  std::string out = "x";
  append_array(out, {1.5F, -0.25F, std::numeric_limits<float>::infinity(), 1e-20F});
  EXPECT_EQ(out, "x[1.5,-0.25,null,1e-20]");
  out.clear();
  append_array(out, {});
  EXPECT_EQ(out, "[]");
}

TEST(JsonText, FloatArrayTextCacheWritesWhatAppendArrayWrites) {
  const std::vector<float> a{0.5F, -1.25F, 3.0F};
  const std::vector<float> b{0.5F, -1.25F, 3.5F};
  const std::vector<float> c{0.5F, -1.25F};
  const std::vector<float> negative_zero{-0.0F, -1.25F, 3.0F};
  FloatArrayTextCache cache;
  // More distinct arrays than the cache holds, repeated and interleaved.
  for (const auto* values : {&a, &a, &b, &a, &c, &b, &c, &a, &negative_zero, &a, &negative_zero}) {
    std::string expected = "{";
    append_array(expected, *values);
    std::string out = "{";
    cache.append(out, *values);
    ASSERT_EQ(out, expected);
  }
}

}  // namespace
}  // namespace vtb::record::json_text
