#include "vtb/record/json_text.hpp"

#include <fmt/format.h>

#include <array>
#include <cstring>

#include "vtb/record/float_text.hpp"
#include "vtb/core/error.hpp"

namespace vtb::record::json_text {

void append_number(std::string& out, double value) {
  if (!std::isfinite(value)) throw RuntimeError(fmt::format("cannot write {} as a JSON number", value));
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

char* write_float(char* out, float value) { return float_text::write_float(out, value); }

char* write_uint(char* out, std::uint32_t value) { return float_text::write_uint(out, value); }

void append_number(std::string& out, float value) {
  if (!std::isfinite(value)) throw RuntimeError(fmt::format("cannot write {} as a JSON number", value));
  std::array<char, kMaxFloatChars> buffer{};
  out.append(buffer.data(), write_float(buffer.data(), value));
}

void append_array(std::string& out, const std::vector<float>& values) {
  const std::size_t start = out.size();
  out.resize(start + float_text::array_room(values.size()));
  char* const begin = out.data() + start;
  char* const end = float_text::write_array(begin, values);
  out.resize(start + static_cast<std::size_t>(end - begin));
}

void append_uint_array(std::string& out, const std::vector<std::uint32_t>& values) {
  const std::size_t start = out.size();
  out.resize(start + float_text::uint_array_room(values.size()));
  char* const begin = out.data() + start;
  char* const end = float_text::write_uint_array(begin, values);
  out.resize(start + static_cast<std::size_t>(end - begin));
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

}  // namespace vtb::record::json_text
