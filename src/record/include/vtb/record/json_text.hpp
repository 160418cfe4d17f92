#pragma once
// Fast JSON text for bulky payloads (laser scans): writing numbers in std::to_chars' shortest
// round-trip form (floats and integer arrays through float_text.hpp, doubles with std::to_chars)
// and scanning flat objects of numbers and number arrays with std::from_chars. The text is
// ordinary JSON; these are only faster paths to it.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/record/float_text.hpp"

namespace vtb::record::json_text {

/// Room write_float needs at `out` (see float_text::kMaxChars).
inline constexpr std::size_t kMaxFloatChars = float_text::kMaxChars;

/// Writes a float at `out` in exactly the form std::to_chars(out, end, value) writes it (shortest
/// round-trip digits, the shorter of fixed and scientific notation, fixed on a tie), or "null"
/// if it is not finite; returns the end. `out` needs kMaxFloatChars bytes of room (bytes past the
/// returned end may be overwritten). See float_text.hpp.
char* write_float(char* out, float value);
/// Writes an unsigned integer in decimal at `out` (room for 10 chars needed); returns the end.
char* write_uint(char* out, std::uint32_t value);

/// Appends a double in shortest round-trip form. A value that is not finite throws RuntimeError:
/// JSON has no NaN or infinity, and a silent null would lose a number.
void append_number(std::string& out, double value);
/// Appends a float in shortest round-trip form for float (read it back with from_chars<float>);
/// RuntimeError if it is not finite.
void append_number(std::string& out, float value);
/// Appends "[a,b,...]" of floats in shortest float form; non-finite → null (the explicit encoding
/// of per-beam arrays: a laser range of +inf is "no return", see vtb.LaserScan's schema).
void append_array(std::string& out, const std::vector<float>& values);
/// Appends "[a,b,...]" of unsigned integers.
void append_uint_array(std::string& out, const std::vector<std::uint32_t>& values);

/// Remembers the text of the last few float arrays it wrote, so that an array that repeats from
/// one message to the next (a scanner's beam azimuths and elevations) is copied, not re-encoded.
/// The text is exactly what append_array writes. One cache per field and thread; not thread-safe.
class FloatArrayTextCache {
 public:
  /// Appends the text of `values` (as append_array would).
  void append(std::string& out, const std::vector<float>& values);

 private:
  static constexpr std::size_t kEntries = 2;
  struct Entry {
    std::vector<float> values;
    std::string text;
  };
  Entry entries_[kEntries];
  std::size_t next_ = 0;  ///< Entry to replace on a miss.
};

/// A cursor over JSON text that reads objects of numbers and arrays of numbers. Every method
/// throws InputError ("JSON at offset N: ...") on anything it does not expect.
class Scanner {
 public:
  explicit Scanner(std::string_view text) : text_(text) {}
  void expect(char c);
  /// Inside an object: reads the next key (true) or the closing '}' (false).
  bool next_key(std::string_view& key);
  /// A number; null reads as `null_value`.
  double number(double null_value);
  /// A number read as float directly (exact for text written by append_number(float)).
  float number_float(float null_value);
  /// An array of floats; calls f(float) per element (null reads as `null_value`).
  template <class F>
  void float_array(float null_value, F&& f) {
    elements([&] { f(number_float(null_value)); });
  }
  /// An array of numbers; calls f(double) per element (null reads as `null_value`).
  template <class F>
  void array(double null_value, F&& f) {
    elements([&] { f(number(null_value)); });
  }
  /// The rest must be white space.
  void finish();

 private:
  void skip_space() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\n' || text_[pos_] == '\t' || text_[pos_] == '\r')) ++pos_;
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  char take() { return pos_ < text_.size() ? text_[pos_++] : '\0'; }
  [[noreturn]] void fail(std::string_view what) const;
  /// "[" element ("," element)* "]" or "[]"; read_element reads one element.
  template <class ReadElement>
  void elements(ReadElement&& read_element) {
    expect('[');
    skip_space();
    if (peek() == ']') {
      ++pos_;
      return;
    }
    for (;;) {
      read_element();
      skip_space();
      const char c = take();
      if (c == ']') return;
      if (c != ',') fail("expected ',' or ']' in an array");
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  bool first_key_ = true;
};

}  // namespace vtb::record::json_text
