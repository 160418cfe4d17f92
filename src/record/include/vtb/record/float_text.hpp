#pragma once
// Shortest round-trip decimal text of floats, the hot path of recording sensor data as JSON.
//
// The digits are those of std::to_chars(float): the shortest decimal that reads back as the same
// float, the closest of those to the exact value, ties to even; the text is std::to_chars' plain
// form (the shorter of fixed and scientific notation, fixed on a tie). The digits are found with
// Giulietti's Schubfach method (one 64-bit scale factor per decimal exponent, three products per
// float, no loop but for the rare trailing zeros), the text is assembled in registers. Arrays are
// converted eight floats at a time with AVX2 where the CPU has it (checked at run time; a plain
// decimal is then one byte shuffle of its digits); both paths write the same bytes, which
// is checked against std::to_chars for every one of the 2^32 bit patterns by the opt-in test
// FloatText.EveryBitPatternAsToChars (VTB_FLOAT_TEXT_EXHAUSTIVE=1), and on a sweep in every run.

#include <cstddef>
#include <cstdint>
#include <span>

namespace vtb::record::float_text {

/// Room write_float needs at `out`: the longest text it produces (15 characters, a negative float
/// with 9 digits in scientific notation such as "-1.00000075e-36") plus the slack its fixed-size
/// stores write past the end.
inline constexpr std::size_t kMaxChars = 32;

/// value = significand * 10^exponent, significand without trailing decimal zeros (< 10^9).
struct Decimal {
  std::uint32_t significand = 0;
  int exponent = 0;
  friend bool operator==(const Decimal&, const Decimal&) = default;
};

/// The shortest decimal of a positive, finite, nonzero float (anything else: unspecified result).
Decimal shortest(float value);

/// Writes `value` as std::to_chars writes it, or "null" if it is not finite; returns the end.
/// Needs kMaxChars bytes of room at `out`; bytes past the returned end may be overwritten.
char* write_float(char* out, float value);

/// Instruction sets the array writer has a path for.
enum class Isa { kScalar, kAvx2 };
/// Whether this build and CPU can run `isa`.
bool available(Isa isa);
/// The fastest available path (what write_array(out, values) uses).
Isa best_isa();

/// Room write_array needs for `count` floats: at most 16 characters per element with its comma,
/// the brackets, and the slack of the last element's stores.
constexpr std::size_t array_room(std::size_t count) { return 2 + 16 * count + kMaxChars; }

/// Writes "[a,b,...]" (each element as write_float writes it) at `out`; returns the end. Needs
/// array_room(values.size()) bytes of room. `isa` must be available.
char* write_array(char* out, std::span<const float> values, Isa isa);
char* write_array(char* out, std::span<const float> values);

/// Writes an unsigned integer in decimal (the same digit code); needs 10 bytes of room.
char* write_uint(char* out, std::uint32_t value);

/// Room write_uint_array needs for `count` integers.
constexpr std::size_t uint_array_room(std::size_t count) { return 2 + 11 * count + 8; }
/// Writes "[a,b,...]" of unsigned integers at `out` (eight at a time with AVX2 where the CPU
/// has it); returns the end. Needs uint_array_room(values.size()) bytes of room.
char* write_uint_array(char* out, std::span<const std::uint32_t> values, Isa isa);
char* write_uint_array(char* out, std::span<const std::uint32_t> values);

}  // namespace vtb::record::float_text
