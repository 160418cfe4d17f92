#include "vtb/board/json_text.hpp"

#include <fmt/format.h>

#include <array>
#include <cstring>

#include "vtb/core/error.hpp"

namespace vtb::json_text {

void append_number(std::string& out, double value) {
  if (!std::isfinite(value)) {
    out += "null";
    return;
  }
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

namespace {

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/// Writes the 9 decimal digits of `value` < 10^9, zero-padded, at `out` (independent
/// multiplications, no loop-carried chain).
void nine_digits(char* out, std::uint32_t value) {
  const std::uint32_t high = value / 100000000;
  const std::uint32_t rest = value % 100000000;
  const std::uint32_t a = rest / 10000;
  const std::uint32_t b = rest % 10000;
  out[0] = static_cast<char>('0' + high);
  std::memcpy(out + 1, kDigitPairs + 2 * (a / 100), 2);
  std::memcpy(out + 3, kDigitPairs + 2 * (a % 100), 2);
  std::memcpy(out + 5, kDigitPairs + 2 * (b / 100), 2);
  std::memcpy(out + 7, kDigitPairs + 2 * (b % 100), 2);
}

int digit_count(std::uint32_t value) {
  // Comparisons, not a chain of divisions: this is on the hot path of every float written.
  if (value < 10000) return value < 100 ? (value < 10 ? 1 : 2) : (value < 1000 ? 3 : 4);
  if (value < 100000000) {
    return value < 1000000 ? (value < 100000 ? 5 : 6) : (value < 10000000 ? 7 : 8);
  }
  return value < 1000000000 ? 9 : 10;
}

constexpr char kZeros[] = "0000000000000000";

}  // namespace

// Every copy below has a fixed size of 16 bytes (inlined moves, no library calls); the bytes it
// writes past the end of the number are overwritten by whatever comes next. Hence the room of
// kMaxFloatChars (32) bytes the caller provides.
char* write_float(char* out, float value) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  if ((bits & 0x7F800000U) == 0x7F800000U) {  // infinite or NaN
    std::memcpy(out, "null", 4);
    return out + 4;
  }
  if ((bits & 0x80000000U) != 0) *out++ = '-';
  if ((bits & 0x7FFFFFFFU) == 0) {
    *out = '0';
    return out + 1;
  }
  // Shortest digits that read back as the same float (Dragonbox, as fmt uses it; trailing zeros
  // removed): value = significand * 10^exponent, significand < 10^9.
  const auto decimal = fmt::detail::dragonbox::to_decimal(std::fabs(value));
  const std::uint32_t significand = decimal.significand;
  const int exponent = decimal.exponent;
  const int n = digit_count(significand);
  char buffer[9 + 16] = {};
  nine_digits(buffer, significand);
  const char* const digits = buffer + 9 - n;  // n digits, then 16 - n bytes of slack
  const int sci_exponent = exponent + n - 1;
  // std::to_chars' plain form: the shorter of fixed and scientific notation, fixed on a tie.
  const int sci_length = n + (n > 1 ? 1 : 0) + 2 + (sci_exponent <= -100 || sci_exponent >= 100 ? 3 : 2);
  const int fixed_length = exponent >= 0 ? n + exponent : (n + exponent > 0 ? n + 1 : 2 - exponent);
  if (fixed_length <= sci_length) {
    if (exponent > 0) {
      // An integer of more digits than the shortest form has (|value| >= 2^24): std::to_chars
      // writes its exact digits, not the shortest ones padded with zeros (123456792, not
      // 123456790). Both read back as the same float; the exact ones keep the text unchanged.
      auto integer = static_cast<std::uint64_t>(std::fabs(value));
      char reversed[24];
      int count = 0;
      do {
        reversed[count++] = static_cast<char>('0' + integer % 10);
        integer /= 10;
      } while (integer != 0);
      for (int i = 0; i < count; ++i) out[i] = reversed[count - 1 - i];
      return out + count;
    }
    if (exponent == 0) {  // ddd
      std::memcpy(out, digits, 16);
      return out + n;
    }
    if (n + exponent > 0) {  // dd.ddd
      const int integer_digits = n + exponent;
      std::memcpy(out, digits, 16);
      out[integer_digits] = '.';
      std::memcpy(out + integer_digits + 1, digits + integer_digits, 16);
      return out + n + 1;
    }
    const int zeros = -exponent - n;  // 0.000ddd (fixed_length <= 15, so at most 12 zeros)
    out[0] = '0';
    out[1] = '.';
    std::memcpy(out + 2, kZeros, 16);
    std::memcpy(out + 2 + zeros, digits, 16);
    return out + 2 + zeros + n;
  }
  // d[.ddd]e[+-]XX
  out[0] = digits[0];
  char* p = out + 1;
  if (n > 1) {
    *p = '.';
    std::memcpy(p + 1, digits + 1, 16);
    p += n;
  }
  *p++ = 'e';
  *p++ = sci_exponent < 0 ? '-' : '+';
  const int magnitude = sci_exponent < 0 ? -sci_exponent : sci_exponent;
  if (magnitude >= 100) *p++ = static_cast<char>('0' + magnitude / 100);
  std::memcpy(p, kDigitPairs + 2 * (magnitude % 100), 2);
  return p + 2;
}

char* write_uint(char* out, std::uint32_t value) {
  char* end = out + digit_count(value);
  char* p = end;
  while (value >= 100) {
    const std::uint32_t pair = value % 100;
    value /= 100;
    p -= 2;
    std::memcpy(p, kDigitPairs + 2 * pair, 2);
  }
  if (value >= 10) {
    std::memcpy(p - 2, kDigitPairs + 2 * value, 2);
  } else {
    p[-1] = static_cast<char>('0' + value);
  }
  return end;
}

void append_number(std::string& out, float value) {
  std::array<char, kMaxFloatChars> buffer{};
  out.append(buffer.data(), write_float(buffer.data(), value));
}

void append_array(std::string& out, const std::vector<float>& values) {
  const std::size_t start = out.size();
  out.resize(start + 2 + values.size() * (kMaxFloatChars + 1));
  char* const begin = out.data() + start;
  char* p = begin;
  *p++ = '[';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) *p++ = ',';
    p = write_float(p, values[i]);
  }
  *p++ = ']';
  out.resize(start + static_cast<std::size_t>(p - begin));
}

void FloatArrayTextCache::append(std::string& out, const std::vector<float>& values) {
  const auto same = [&](const Entry& e) {  // bitwise, so that -0 and NaN payloads count as different
    return e.values.size() == values.size() &&
           (values.empty() || std::memcmp(e.values.data(), values.data(), values.size() * sizeof(float)) == 0);
  };
  for (const Entry& e : entries_) {
    if (!e.text.empty() && same(e)) {
      out += e.text;
      return;
    }
  }
  const std::size_t start = out.size();
  append_array(out, values);
  Entry& e = entries_[next_];
  next_ = (next_ + 1) % kEntries;
  e.values = values;
  e.text.assign(out, start, std::string::npos);
}

void Scanner::fail(std::string_view what) const {
  throw InputError(fmt::format("JSON at offset {}: {}", pos_, what));
}

void Scanner::expect(char c) {
  skip_space();
  if (take() != c) fail(fmt::format("expected '{}'", c));
  if (c == '{') first_key_ = true;
}

bool Scanner::next_key(std::string_view& key) {
  skip_space();
  if (peek() == '}') {
    ++pos_;
    return false;
  }
  if (!first_key_) {
    if (take() != ',') fail("expected ',' or '}' in an object");
    skip_space();
  }
  first_key_ = false;
  if (take() != '"') fail("expected a key");
  const std::size_t start = pos_;
  while (pos_ < text_.size() && text_[pos_] != '"') {
    if (text_[pos_] == '\\') fail("escaped characters in keys are not supported here");
    ++pos_;
  }
  if (pos_ >= text_.size()) fail("unterminated key");
  key = text_.substr(start, pos_ - start);
  ++pos_;
  skip_space();
  if (take() != ':') fail("expected ':'");
  return true;
}

float Scanner::number_float(float null_value) {
  skip_space();
  if (text_.substr(pos_, 4) == "null") {
    pos_ += 4;
    return null_value;
  }
  float value = 0.0F;
  const char* begin = text_.data() + pos_;
  const auto result = std::from_chars(begin, text_.data() + text_.size(), value);
  if (result.ec != std::errc() || result.ptr == begin) fail("expected a number");
  pos_ += static_cast<std::size_t>(result.ptr - begin);
  return value;
}

double Scanner::number(double null_value) {
  skip_space();
  if (text_.substr(pos_, 4) == "null") {
    pos_ += 4;
    return null_value;
  }
  double value = 0.0;
  const char* begin = text_.data() + pos_;
  const auto result = std::from_chars(begin, text_.data() + text_.size(), value);
  if (result.ec != std::errc() || result.ptr == begin) fail("expected a number");
  pos_ += static_cast<std::size_t>(result.ptr - begin);
  return value;
}

void Scanner::finish() {
  skip_space();
  if (pos_ != text_.size()) fail("unexpected text after the value");
}

}  // namespace vtb::json_text
