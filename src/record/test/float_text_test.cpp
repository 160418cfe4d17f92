#include "vtb/record/float_text.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace vtb::record::float_text {
namespace {

// What the writers must produce: std::to_chars' text, null for non-finite values.
void append_reference(std::string& out, float value) {
  if (!std::isfinite(value)) {
    out += "null";
    return;
  }
  char buffer[64];
  out.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr);
}

std::string reference_array(const std::vector<float>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ',';
    append_reference(out, values[i]);
  }
  return out + "]";
}

// Into a heap block of exactly array_room() bytes, so that AddressSanitizer sees any store past it.
std::string array_text(const std::vector<float>& values, Isa isa) {
  const std::size_t room = array_room(values.size());
  const auto buffer = std::make_unique<char[]>(room);
  const char* end = write_array(buffer.get(), values, isa);
  EXPECT_LE(static_cast<std::size_t>(end - buffer.get()), room);
  return std::string(static_cast<const char*>(buffer.get()), end);
}

float from_bits(std::uint32_t bits) { return std::bit_cast<float>(bits); }

// Bit patterns where shortest-digit algorithms go wrong if they do: a sweep over the whole range,
// every power of two (the asymmetric interval) and its neighbours, the smallest subnormals, the
// switch between fixed and scientific notation, integers around 2^24, the largest floats.
std::vector<float> hard_values() {
  std::vector<float> v;
  for (std::uint64_t bits = 0; bits <= 0xFFFFFFFFULL; bits += 4093) v.push_back(from_bits(static_cast<std::uint32_t>(bits)));
  for (std::uint32_t e = 0; e < 256; ++e) {
    for (std::uint32_t d = 0; d < 5; ++d) {
      for (std::uint32_t sign : {0U, 0x80000000U}) {
        v.push_back(from_bits(sign | (e << 23) | d));
        if (e > 0) v.push_back(from_bits(sign | ((e << 23) - 1 - d)));
      }
    }
  }
  for (std::uint32_t bits = 1; bits < 20000; ++bits) v.push_back(from_bits(bits));
  for (float x : {1e-5F, 1e-4F, 1e-3F, 1e7F, 1e8F, 1e9F, 1e10F, 16777216.0F, 123456789.0F, 0.1F, 0.3F, 81.9F,
                  std::numeric_limits<float>::max(), std::numeric_limits<float>::min(), std::numeric_limits<float>::epsilon(),
                  std::numeric_limits<float>::denorm_min(), std::numeric_limits<float>::infinity(),
                  std::numeric_limits<float>::quiet_NaN(), 0.0F, -0.0F}) {
    const auto bits = std::bit_cast<std::uint32_t>(x);
    for (std::uint32_t d = 0; d < 64; ++d) {
      v.push_back(from_bits(bits + d));
      v.push_back(from_bits(bits - d));
      v.push_back(-from_bits(bits + d));
    }
  }
  return v;
}

void expect_writes_to_chars(Isa isa) {
  const std::vector<float> values = hard_values();
  ASSERT_GT(values.size(), 1'070'000U);
  // Arrays of 1000: every lane position of the 8-wide path meets every kind of value.
  for (std::size_t start = 0; start < values.size(); start += 1000) {
    const std::vector<float> chunk(values.begin() + static_cast<std::ptrdiff_t>(start),
                                   values.begin() + static_cast<std::ptrdiff_t>(std::min(values.size(), start + 1000)));
    const std::string text = array_text(chunk, isa);
    const std::string expected = reference_array(chunk);
    ASSERT_EQ(text, expected) << "array starting at value " << start;
  }
}

TEST(FloatText, ScalarArraysWriteWhatToCharsWrites) { expect_writes_to_chars(Isa::kScalar); }

TEST(FloatText, Avx2ArraysWriteWhatToCharsWrites) {
  if (!available(Isa::kAvx2)) GTEST_SKIP() << "this CPU (or build) has no AVX2";
  expect_writes_to_chars(Isa::kAvx2);
}

TEST(FloatText, SingleFloatsWriteWhatToCharsWriteAndReadBack) {
  for (float value : hard_values()) {
    char buffer[kMaxChars];
    const std::string text(buffer, write_float(buffer, value));
    std::string expected;
    append_reference(expected, value);
    ASSERT_EQ(text, expected) << "bits 0x" << std::hex << std::bit_cast<std::uint32_t>(value);
    if (std::isfinite(value)) {
      float back = 0.0F;
      std::from_chars(text.data(), text.data() + text.size(), back);
      ASSERT_EQ(std::bit_cast<std::uint32_t>(back), std::bit_cast<std::uint32_t>(value)) << text;
    }
  }
}

TEST(FloatText, ShortestDecimals) {
  EXPECT_EQ(shortest(0.1F), (Decimal{1, -1}));
  EXPECT_EQ(shortest(1.0F), (Decimal{1, 0}));
  EXPECT_EQ(shortest(100.0F), (Decimal{1, 2}));                // trailing zeros removed
  EXPECT_EQ(shortest(16777216.0F), (Decimal{16777216, 0}));     // 2^24
  EXPECT_EQ(shortest(123456792.0F), (Decimal{12345679, 1}));    // shortest, not exact
  EXPECT_EQ(shortest(std::numeric_limits<float>::max()), (Decimal{34028235, 31}));
  EXPECT_EQ(shortest(std::numeric_limits<float>::denorm_min()), (Decimal{1, -45}));
  EXPECT_EQ(shortest(std::numeric_limits<float>::min()), (Decimal{11754944, -45}));
  EXPECT_EQ(shortest(-2.5F), (Decimal{25, -1}));  // the sign is the caller's
}

TEST(FloatText, ArraysOfEveryLengthWithSpecialValues) {
  const std::vector<float> pool{1.5F, -0.0F, std::numeric_limits<float>::infinity(), 0.0F, 1e-7F, -3.25e12F,
                                std::numeric_limits<float>::quiet_NaN(), 123456792.0F, 0.000123F, 9.999999e-5F,
                                -std::numeric_limits<float>::infinity(), 7.0F};
  for (std::size_t n = 0; n <= 40; ++n) {
    std::vector<float> values;
    for (std::size_t i = 0; i < n; ++i) values.push_back(pool[(i * 7 + n) % pool.size()]);
    const std::string expected = reference_array(values);
    EXPECT_EQ(array_text(values, Isa::kScalar), expected) << n;
    if (available(Isa::kAvx2)) {
      EXPECT_EQ(array_text(values, Isa::kAvx2), expected) << n;
    }
    std::string out(array_room(n), '\0');
    out.resize(static_cast<std::size_t>(write_array(out.data(), values) - out.data()));
    EXPECT_EQ(out, expected) << n;
  }
  EXPECT_EQ(array_text({}, Isa::kScalar), "[]");
  EXPECT_EQ(best_isa() == Isa::kAvx2, available(Isa::kAvx2));
}

TEST(FloatText, ArrayRoomHoldsArraysOfTheLongestTexts) {
  // Negative floats with 9 digits and a two-digit negative exponent: the longest texts (15
  // characters, the maximum over all 2^32 patterns); the first of them is at 0x83AA242D.
  std::vector<float> longest;
  for (std::uint32_t bits = 0x83AA2400U; longest.size() < 100; ++bits) {
    std::string text;
    append_reference(text, from_bits(bits));
    if (text.size() == 15) longest.push_back(from_bits(bits));
  }
  for (std::size_t n : {1U, 7U, 8U, 9U, 100U}) {
    const std::vector<float> values(longest.begin(), longest.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_EQ(array_text(values, Isa::kScalar), reference_array(values));
    if (available(Isa::kAvx2)) {
      EXPECT_EQ(array_text(values, Isa::kAvx2), reference_array(values));
    }
    EXPECT_EQ(reference_array(values).size(), 2 + 16 * n - 1);  // 15 characters and a comma each
  }
}

TEST(FloatText, WriteUintWritesDecimal) {
  std::vector<std::uint32_t> values{0U, 4294967295U, 4294967294U};
  for (std::uint32_t p = 1; p <= 1000000000U; p *= 10) {
    for (std::uint32_t v : {p - 1, p, p + 1, 2 * p, 9 * p}) values.push_back(v);
    if (p == 1000000000U) break;
  }
  for (std::uint64_t v = 0; v <= 0xFFFFFFFFULL; v += 65521) values.push_back(static_cast<std::uint32_t>(v));
  for (std::uint32_t v : values) {
    char buffer[16];
    ASSERT_EQ(std::string(buffer, write_uint(buffer, v)), std::to_string(v));
  }
  // Arrays of every length up to 40 from those values: batches of small ones (the vector path),
  // batches with one of 10^8 or more (the scalar fallback), and the tail.
  std::vector<std::uint32_t> small;
  for (std::uint32_t v : values) {
    if (v < 100000000U) small.push_back(v);
  }
  for (const auto* pool : {&values, &small}) {
    for (std::size_t n = 0; n <= 40; ++n) {
      std::vector<std::uint32_t> array;
      for (std::size_t i = 0; i < n; ++i) array.push_back((*pool)[(i * 13 + n * 5) % pool->size()]);
      std::string expected = "[";
      for (std::size_t i = 0; i < n; ++i) {
        if (i > 0) expected += ',';
        expected += std::to_string(array[i]);  // appended: `"," + std::to_string()` trips GCC 12's -Wrestrict at -O3
      }
      expected += "]";
      for (Isa isa : {Isa::kScalar, Isa::kAvx2}) {
        if (!available(isa)) continue;
        const auto buffer = std::make_unique<char[]>(uint_array_room(n));
        const char* end = write_uint_array(buffer.get(), array, isa);
        ASSERT_EQ(std::string(static_cast<const char*>(buffer.get()), end), expected) << n;
      }
    }
  }
}

// All 2^32 bit patterns, through every available path (about a minute per path on 2 cores):
// VTB_FLOAT_TEXT_EXHAUSTIVE=1 build/release/src/board/board_test --gtest_filter='FloatText.Every*'
TEST(FloatText, EveryBitPatternAsToChars) {
  const char* on = std::getenv("VTB_FLOAT_TEXT_EXHAUSTIVE");
  if (on == nullptr || std::string(on) != "1") GTEST_SKIP() << "set VTB_FLOAT_TEXT_EXHAUSTIVE=1 to run";
  for (Isa isa : {Isa::kScalar, Isa::kAvx2}) {
    if (!available(isa)) continue;
    std::atomic<std::uint64_t> mismatches{0};
    std::atomic<std::uint64_t> first_mismatch{~std::uint64_t{0}};
    const unsigned threads = std::max(1U, std::thread::hardware_concurrency());
    const std::uint64_t per_thread = (std::uint64_t{1} << 32) / threads + 1;
    std::vector<std::thread> pool;
    for (unsigned t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] {
        const std::uint64_t begin = t * per_thread;
        const std::uint64_t end = std::min(std::uint64_t{1} << 32, begin + per_thread);
        std::vector<float> values;
        for (std::uint64_t block = begin; block < end; block += 4096) {
          values.clear();
          for (std::uint64_t b = block; b < std::min(end, block + 4096); ++b) values.push_back(from_bits(static_cast<std::uint32_t>(b)));
          if (array_text(values, isa) != reference_array(values)) {
            ++mismatches;
            std::uint64_t expected = first_mismatch.load();
            while (block < expected && !first_mismatch.compare_exchange_weak(expected, block)) {
            }
          }
        }
      });
    }
    for (auto& thread : pool) thread.join();
    EXPECT_EQ(mismatches.load(), 0U) << (isa == Isa::kAvx2 ? "avx2" : "scalar") << ": first block 0x" << std::hex
                                     << first_mismatch.load();
  }
}

}  // namespace
}  // namespace vtb::record::float_text
