#include "vtb/board/json_text.hpp"

#include <fmt/format.h>

#include <array>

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

void append_number(std::string& out, float value) {
  if (!std::isfinite(value)) {
    out += "null";
    return;
  }
  std::array<char, 24> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

void append_array(std::string& out, const std::vector<float>& values) {
  out += '[';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ',';
    append_number(out, values[i]);
  }
  out += ']';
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
