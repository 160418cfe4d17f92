#include "vtb/record/float_text.hpp"

#include <array>
#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define VTB_FLOAT_TEXT_AVX2 1
#include <immintrin.h>
#else
#define VTB_FLOAT_TEXT_AVX2 0
#endif

namespace vtb::record::float_text {
namespace {

// ---------------------------------------------------------------------------------------------
// Scale factors. For a float c * 2^q the decimal exponent is k = floor(log10(2^q)) (Schubfach's
// choice: one ulp of the float spans 1 to 10 units of 10^k), and the scaled values are products
// with g(k) = floor(10^-k * 2^(63 - b)) + 1, b = floor(log2(10^-k)), a 64-bit number in
// [2^63, 2^64). The table is computed here at compile time with exact integers.

__extension__ using u128 = unsigned __int128;

struct Big {  // unsigned, 32-bit limbs, little endian; large enough for 10^45 * 2^64
  std::array<std::uint32_t, 8> limb{};
};

constexpr Big big_pow10(int e) {
  Big b;
  b.limb[0] = 1;
  for (int i = 0; i < e; ++i) {
    std::uint64_t carry = 0;
    for (auto& l : b.limb) {
      const std::uint64_t v = std::uint64_t{l} * 10 + carry;
      l = static_cast<std::uint32_t>(v);
      carry = v >> 32;
    }
    if (carry != 0) throw std::logic_error("big_pow10 overflow");
  }
  return b;
}

constexpr int bit_length(const Big& b) {
  for (int i = static_cast<int>(b.limb.size()) - 1; i >= 0; --i) {
    if (b.limb[static_cast<std::size_t>(i)] != 0) {
      return 32 * i + 32 - std::countl_zero(b.limb[static_cast<std::size_t>(i)]);
    }
  }
  return 0;
}

constexpr bool bit(const Big& b, int i) { return ((b.limb[static_cast<std::size_t>(i / 32)] >> (i % 32)) & 1U) != 0; }

constexpr int kMinK = -45;  // floor(log10(2^-149)), also for the 3/4 case
constexpr int kMaxK = 31;   // floor(log10(2^104))

constexpr int floor_log2_pow10(int e) { return (e * 1741647) >> 19; }  // floor(log2(10^e)), |e| <= 45

constexpr std::array<std::uint64_t, kMaxK - kMinK + 1> make_scales() {
  std::array<std::uint64_t, kMaxK - kMinK + 1> g{};
  for (int k = kMinK; k <= kMaxK; ++k) {
    const int e = -k;  // g approximates 10^e
    std::uint64_t q = 0;
    int b = 0;
    if (e >= 0) {
      const Big n = big_pow10(e);
      const int length = bit_length(n);
      b = length - 1;
      // The top 64 bits of n (n itself, shifted up, when it is shorter).
      for (int i = 0; i < 64; ++i) {
        const int src = b - i;
        q = (q << 1) | (src >= 0 && bit(n, src) ? 1U : 0U);
      }
    } else {
      // 10^e = 1 / d: q = floor(2^(63 + length(d)) / d) by long division; d = 10^-e <= 10^31 < 2^104.
      u128 d = 1;
      for (int i = 0; i < -e; ++i) d *= 10;
      int length = 0;
      for (u128 x = d; x != 0; x >>= 1) ++length;
      b = -length;  // d is not a power of two, so floor(log2(1/d)) = -length(d)
      u128 r = 1;
      for (int i = 0; i < 63 + length; ++i) {
        r <<= 1;  // r < d before the shift
        q <<= 1;
        if (r >= d) {
          r -= d;
          q |= 1;
        }
      }
    }
    if (b != floor_log2_pow10(e) || (q >> 63) != 1) throw std::logic_error("scale table");
    g[static_cast<std::size_t>(k - kMinK)] = q + 1;
  }
  return g;
}

constexpr auto kScale = make_scales();

constexpr std::array<std::uint32_t, 10> kPow10 = {1,      10,      100,      1000,      10000,
                                                  100000, 1000000, 10000000, 100000000, 1000000000};

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

// ---------------------------------------------------------------------------------------------
// Scalar digits.

// floor(g * c * 2^h / 2^64) as Schubfach's rop(): the integer part (4 * value / 10^k, two
// fraction bits) with a sticky lowest bit that tells whether anything was cut off.
[[gnu::always_inline]] inline std::uint32_t round_to_odd(std::uint64_t g, std::uint64_t cp) {
  const auto x1 = static_cast<std::uint64_t>((static_cast<u128>(g) * cp) >> 64);
  return static_cast<std::uint32_t>(x1 >> 32) | static_cast<std::uint32_t>((x1 & 0xFFFFFFFFU) != 0);
}

// Positive, finite, nonzero bits. The result may have trailing zeros.
[[gnu::always_inline]] inline Decimal to_decimal(std::uint32_t bits) {
  const std::uint32_t t = bits & 0x7FFFFFU;
  const int e = static_cast<int>(bits >> 23);
  const std::uint32_t c = e != 0 ? t | 0x800000U : t;
  const int q = (e != 0 ? e : 1) - 150;
  const std::uint32_t open = c & 1U;  // an odd significand excludes the interval's ends
  const std::uint64_t cb = std::uint64_t{c} << 2;
  const std::uint64_t cbr = cb + 2;
  std::uint64_t cbl = 0;
  int k = 0;
  if (t != 0 || e <= 1) {
    cbl = cb - 2;
    k = (q * 1262611) >> 22;  // floor(log10(2^q))
  } else {                    // a power of two: the gap below is half the gap above
    cbl = cb - 1;
    k = (q * 1262611 - 524031) >> 22;  // floor(log10(3/4 * 2^q))
  }
  const int h = q + floor_log2_pow10(-k) + 33;
  const std::uint64_t g = kScale[static_cast<std::size_t>(k - kMinK)];
  const std::uint32_t vb = round_to_odd(g, cb << h);
  const std::uint32_t vbl = round_to_odd(g, cbl << h);
  const std::uint32_t vbr = round_to_odd(g, cbr << h);
  const std::uint32_t s = vb >> 2;  // floor(value / 10^k)
  // A multiple of 10 * 10^k in the interval is shorter; there is at most one.
  const std::uint32_t s10 = s / 10;
  const std::uint32_t sp10 = s10 * 10;
  const auto upin = static_cast<std::uint32_t>(vbl + open <= (sp10 << 2));
  const auto wpin = static_cast<std::uint32_t>(((sp10 + 10) << 2) + open <= vbr);
  // Otherwise s or s + 1 (at least one is inside): the one inside, or the closer, or the even.
  const std::uint32_t s1 = s + 1;
  const auto uin = static_cast<std::uint32_t>(vbl + open <= (s << 2));
  const auto win = static_cast<std::uint32_t>((s1 << 2) + open <= vbr);
  const auto cmp = static_cast<std::int32_t>(vb - ((s + s1) << 1));
  const std::uint32_t closer_s = static_cast<std::uint32_t>(cmp < 0) | (static_cast<std::uint32_t>(cmp == 0) & ~s & 1U);
  const std::uint32_t pick_s = uin & ((win ^ 1U) | closer_s);
  // Selections by masks: which way they go depends on the digits, so branches would mispredict.
  const std::uint32_t longer = s1 - pick_s;
  const std::uint32_t shorter = upin | wpin;
  const std::uint32_t short_value = s10 + (upin ^ 1U);
  const std::uint32_t mask = 0U - shorter;
  return {longer ^ ((longer ^ short_value) & mask), k + static_cast<int>(shorter)};
}

[[gnu::always_inline]] inline bool divisible_by_10(std::uint32_t x) { return std::rotr(x * 0xCCCCCCCDU, 1) <= 0x19999999U; }

[[gnu::always_inline]] inline Decimal shortest_bits(std::uint32_t bits) {
  Decimal d = to_decimal(bits);
  if (divisible_by_10(d.significand)) [[unlikely]] {  // rare in measured data
    do {
      d.significand /= 10;
      ++d.exponent;
    } while (divisible_by_10(d.significand));
  }
  return d;
}

struct DigitCountTable {
  std::array<std::uint64_t, 32> v{};
  constexpr DigitCountTable() {
    for (int i = 0; i < 32; ++i) {  // for x in [2^i, 2^(i+1)): digits(x) = (x + v[i]) >> 32
      const std::uint64_t lo = std::uint64_t{1} << i;
      const std::uint64_t hi = std::uint64_t{1} << (i + 1);
      int d = 1;
      std::uint64_t p = 10;
      while (p <= lo) {
        p *= 10;
        ++d;
      }
      v[static_cast<std::size_t>(i)] = p < hi ? ((std::uint64_t(d) + 1) << 32) - p : std::uint64_t(d) << 32;
    }
  }
};
constexpr DigitCountTable kDigitCount{};

[[gnu::always_inline]] inline int digit_count(std::uint32_t x) {
  return static_cast<int>((x + kDigitCount.v[static_cast<std::size_t>(31 - std::countl_zero(x | 1))]) >> 32);
}

// The 8 decimal digits of x < 10^8 as ASCII, the most significant in the lowest byte.
[[gnu::always_inline]] inline std::uint64_t eight_digits(std::uint32_t x) {
  const std::uint64_t high4 = x / 10000;
  const std::uint64_t low4 = x % 10000;
  std::uint64_t v = high4 | (low4 << 32);
  std::uint64_t q = ((v * 10486) >> 20) & 0x0000007F0000007FULL;  // per 32-bit lane: / 100
  v = q | ((v - q * 100) << 16);
  q = ((v * 103) >> 10) & 0x000F000F000F000FULL;  // per 16-bit lane: / 10
  v = q | ((v - q * 10) << 8);
  return v | 0x3030303030303030ULL;
}

/// The digits of a Decimal, left-aligned: character i of the n digits is byte i of lo (i < 8) or
/// of hi; the bytes after the n digits are '0'.
struct DigitText {
  std::uint64_t lo;
  std::uint64_t hi;
};

[[gnu::always_inline]] inline DigitText digit_text(std::uint32_t top_char, std::uint64_t rest) {
  return {(rest << 8) | top_char, (rest >> 56) | 0x3030303030303000ULL};
}

// An integer of more digits than its shortest form has (|value| >= 2^24): std::to_chars writes
// its exact digits, not the shortest ones padded with zeros (123456792, not 123456790). Both read
// back as the same float; the exact ones keep the text unchanged.
char* write_exact_integer(char* out, float magnitude) {
  auto integer = static_cast<std::uint64_t>(magnitude);
  char reversed[24];
  int count = 0;
  do {
    reversed[count++] = static_cast<char>('0' + integer % 10);
    integer /= 10;
  } while (integer != 0);
  for (int i = 0; i < count; ++i) out[i] = reversed[count - 1 - i];
  return out + count;
}

// Writes the n digits (text) times 10^exponent, std::to_chars' plain form. `magnitude` is |value|
// (used only for large integers). Stores are 8 or 16 bytes wide; bytes past the end are slack.
[[gnu::always_inline]] inline char* write_digits(char* out, float magnitude, int n, int exponent, DigitText text) {
  const int int_digits = n + exponent;
  const int sci_length = n + (n > 1 ? 1 : 0) + 4;  // d[.ddd]e+XX: |exponent| < 100 for floats
  const int fixed_length = exponent >= 0 ? int_digits : (int_digits > 0 ? n + 1 : 2 - exponent);
  if (fixed_length <= sci_length) {
    if (exponent < 0) {
      if (int_digits > 0) {  // ddd.ddd: all digits, then the fraction digits again one place on
        const u128 digits = (u128{text.hi} << 64) | text.lo;
        const u128 fraction = digits >> (8 * int_digits);
        std::memcpy(out, &text.lo, 8);
        std::memcpy(out + 8, &text.hi, 8);
        std::memcpy(out + int_digits + 1, &fraction, 16);
        out[int_digits] = '.';
        return out + n + 1;
      }
      // 0.000ddd; fixed_length <= sci_length allows at most 3 zeros after the point.
      std::memcpy(out, "0.000000", 8);
      std::memcpy(out + 2 - int_digits, &text.lo, 8);
      std::memcpy(out + 10 - int_digits, &text.hi, 8);
      return out + 2 - int_digits + n;
    }
    if (exponent == 0) {
      std::memcpy(out, &text.lo, 8);
      std::memcpy(out + 8, &text.hi, 8);
      return out + n;
    }
    return write_exact_integer(out, magnitude);
  }
  // d[.ddd]e[+-]XX
  out[0] = static_cast<char>(text.lo);
  char* p = out + 1;
  if (n > 1) {
    const u128 rest = ((u128{text.hi} << 64) | text.lo) >> 8;
    std::memcpy(out + 2, &rest, 16);
    *p = '.';
    p += n;
  }
  const int sci_exponent = exponent + n - 1;
  *p++ = 'e';
  *p++ = sci_exponent < 0 ? '-' : '+';
  const int magnitude10 = sci_exponent < 0 ? -sci_exponent : sci_exponent;
  std::memcpy(p, kDigitPairs + 2 * magnitude10, 2);
  return p + 2;
}

// Infinite/NaN → "null"; the sign; zero → "0". Returns nullptr for a value still to be written
// (then `out` has moved past the sign).
[[gnu::always_inline]] inline char* write_special(char*& out, std::uint32_t bits) {
  if ((bits & 0x7F800000U) == 0x7F800000U) {
    std::memcpy(out, "null", 4);
    return out + 4;
  }
  if ((bits & 0x80000000U) != 0) *out++ = '-';
  if ((bits & 0x7FFFFFFFU) == 0) {
    *out = '0';
    return out + 1;
  }
  return nullptr;
}

[[gnu::always_inline]] inline char* write_float_scalar(char* out, float value) {
  const auto bits = std::bit_cast<std::uint32_t>(value);
  if (char* end = write_special(out, bits)) return end;
  const Decimal d = shortest_bits(bits & 0x7FFFFFFFU);
  const int n = digit_count(d.significand);
  const std::uint32_t nine = d.significand * kPow10[static_cast<std::size_t>(9 - n)];  // 9 digits
  const DigitText text = digit_text('0' + nine / 100000000, eight_digits(nine % 100000000));
  return write_digits(out, std::bit_cast<float>(bits & 0x7FFFFFFFU), n, d.exponent, text);
}

char* write_array_scalar(char* out, std::span<const float> values) {
  *out++ = '[';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) *out++ = ',';
    out = write_float_scalar(out, values[i]);
  }
  *out++ = ']';
  return out;
}

[[gnu::always_inline]] inline char* write_uint_scalar(char* out, std::uint32_t value) {
  if (value < 100000000) {  // the 8-digit text with its leading zeros shifted out
    const int n = digit_count(value);
    const std::uint64_t text = eight_digits(value) >> (8 * (8 - n));
    std::memcpy(out, &text, 8);
    return out + n;
  }
  const std::uint32_t high = value / 100000000;  // 1..42
  const std::uint64_t low = eight_digits(value % 100000000);
  if (high >= 10) *out++ = static_cast<char>('0' + high / 10);
  *out++ = static_cast<char>('0' + high % 10);
  std::memcpy(out, &low, 8);
  return out + 8;
}

char* write_uint_array_scalar(char* out, std::span<const std::uint32_t> values) {
  *out++ = '[';
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) *out++ = ',';
    out = write_uint_scalar(out, values[i]);
  }
  *out++ = ']';
  return out;
}

// ---------------------------------------------------------------------------------------------
// AVX2: the digits of eight floats at once (the same arithmetic as to_decimal, lane by lane).
// The text of a plain decimal ("12.345", "-0.0012") is one byte shuffle of its digit row; other
// floats (zero, non-finite, integers, scientific notation) go through write_digits.

#if VTB_FLOAT_TEXT_AVX2
#define VTB_AVX2 __attribute__((target("avx2"), always_inline)) inline

// Vector constants are loaded from memory. Written as _mm256_set1_*, GCC 12 builds each one from
// an immediate at every use (mov, vmovd, vpbroadcast) in a function compiled for AVX2 by
// attribute, and it does the same to a plain load of a constant array it can see through; the
// asm load keeps it a single load.
template <typename T, T V>
struct Splat {
  static constexpr std::array<T, 32 / sizeof(T)> make() {
    std::array<T, 32 / sizeof(T)> a{};
    a.fill(V);
    return a;
  }
  alignas(32) static constexpr std::array<T, 32 / sizeof(T)> v = make();
};
template <typename T, std::size_t N>
VTB_AVX2 __m256i load_constant(const std::array<T, N>& v) {
  __m256i r;
  asm("vmovdqa %1, %0" : "=x"(r) : "m"(v));
  return r;
}
#define VTB_SPLAT32(V) load_constant(Splat<std::uint32_t, static_cast<std::uint32_t>(V)>::v)
#define VTB_SPLAT64(V) load_constant(Splat<std::uint64_t, static_cast<std::uint64_t>(V)>::v)
#define VTB_SPLAT16(V) load_constant(Splat<std::uint16_t, static_cast<std::uint16_t>(V)>::v)

// The plain-decimal shapes "ddd.ddd" and "0.000ddd", with or without a minus sign, as byte
// shuffles of the left-aligned digits: shape = m + 3 + 13 * negative, where m (-3..9) is the
// number of digits before the point (m <= 0: -m zeros after it). Output byte p is digit
// index[shape][p] of the row (0x80: none) or'ed with chars[shape][p] ('-', '.', '0').
constexpr int kShapes = 26;
struct ShapeTables {
  alignas(16) std::array<std::array<unsigned char, 16>, kShapes> index{};
  alignas(16) std::array<std::array<unsigned char, 16>, kShapes> chars{};
  constexpr ShapeTables() {
    for (int shape = 0; shape < kShapes; ++shape) {
      const int negative = shape / 13;
      const int m = shape % 13 - 3;
      for (int p = 0; p < 16; ++p) {
        auto& index_byte = index[static_cast<std::size_t>(shape)][static_cast<std::size_t>(p)];
        auto& char_byte = chars[static_cast<std::size_t>(shape)][static_cast<std::size_t>(p)];
        index_byte = 0x80;
        char_byte = 0;
        const int q = p - negative;
        int digit = -1;
        if (q < 0) {
          char_byte = '-';
        } else if (m > 0) {
          if (q < m) digit = q;
          else if (q == m) char_byte = '.';
          else digit = q - 1;
        } else {
          if (q == 1) char_byte = '.';
          else if (q < 2 - m) char_byte = '0';
          else digit = q - 2 + m;
        }
        if (digit >= 0 && digit < 16) index_byte = static_cast<unsigned char>(digit);
      }
    }
  }
};
constexpr ShapeTables kShapeTables{};

struct Batch {  // lane i: the digits of float i (unspecified for zero, infinite and NaN lanes)
  alignas(32) std::int32_t exponent[8];
  alignas(32) std::int32_t count[8];
  alignas(32) std::int32_t shape[8];   // index into kShapeTables, or -1: write_digits decides
  alignas(32) std::int32_t length[8];  // of the text, where shape >= 0
  alignas(32) std::uint64_t rows[8][2];  // the 9 digits left-aligned, then '0's
};

VTB_AVX2 __m256i mulhi_epu32(__m256i a, __m256i b) {  // high 32 bits of a * b per 32-bit lane
  const __m256i even = _mm256_srli_epi64(_mm256_mul_epu32(a, b), 32);
  const __m256i odd = _mm256_mul_epu32(_mm256_srli_epi64(a, 32), _mm256_srli_epi64(b, 32));
  return _mm256_blend_epi32(even, odd, 0xAA);
}

VTB_AVX2 __m256i le_epi32(__m256i a, __m256i b) {  // a <= b (signed)
  return _mm256_xor_si256(_mm256_cmpgt_epi32(a, b), VTB_SPLAT32(-1));
}

VTB_AVX2 __m256i le_epu32(__m256i a, __m256i b) { return _mm256_cmpeq_epi32(_mm256_min_epu32(a, b), a); }

// round_to_odd for 4 lanes of 64 bits: g * c = hi * 2^32 + lo with 32-bit halves of g, and
// floor(g * c * 2^h / 2^64) = (hi << (32 - shift)) + (lo >> shift), shift = 64 - h in 28..31.
VTB_AVX2 __m256i round_to_odd4(__m256i g, __m256i g_high, __m256i c, __m256i shift, __m256i shift32) {
  const __m256i lo = _mm256_mul_epu32(g, c);
  const __m256i hi = _mm256_mul_epu32(g_high, c);
  const __m256i x1 = _mm256_add_epi64(_mm256_sllv_epi64(hi, shift32), _mm256_srlv_epi64(lo, shift));
  const __m256i cut = _mm256_and_si256(x1, VTB_SPLAT64(0xFFFFFFFF));
  const __m256i exact = _mm256_cmpeq_epi64(cut, _mm256_setzero_si256());
  return _mm256_or_si256(_mm256_srli_epi64(x1, 32), _mm256_andnot_si256(exact, VTB_SPLAT64(1)));
}

template <int H>
VTB_AVX2 __m128i half(__m256i v) {
  return H != 0 ? _mm256_extracti128_si256(v, 1) : _mm256_castsi256_si128(v);
}

template <int H>
VTB_AVX2 void round_half(__m256i scale_index, __m256i shift, __m256i shift32, __m256i cb, __m256i cbl, __m256i cbr,
                         __m256i& vb, __m256i& vbl, __m256i& vbr) {
  const __m256i g = _mm256_i32gather_epi64(reinterpret_cast<const long long*>(kScale.data()), half<H>(scale_index), 8);
  const __m256i g_high = _mm256_srli_epi64(g, 32);
  const __m256i s = _mm256_cvtepu32_epi64(half<H>(shift));
  const __m256i s32 = _mm256_cvtepu32_epi64(half<H>(shift32));
  vb = round_to_odd4(g, g_high, _mm256_cvtepu32_epi64(half<H>(cb)), s, s32);
  vbl = round_to_odd4(g, g_high, _mm256_cvtepu32_epi64(half<H>(cbl)), s, s32);
  vbr = round_to_odd4(g, g_high, _mm256_cvtepu32_epi64(half<H>(cbr)), s, s32);
}

VTB_AVX2 __m256i low_dwords(__m256i a, __m256i b) {  // the low dwords of a's 4 qwords, then b's
  const __m256i index = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
  return _mm256_permute2x128_si256(_mm256_permutevar8x32_epi32(a, index), _mm256_permutevar8x32_epi32(b, index), 0x20);
}

constexpr std::uint32_t inverse_pow5(int j) {  // 5^-j mod 2^32
  std::uint32_t inv = 1;
  for (int i = 0; i < j; ++i) inv *= 0xCCCCCCCDU;
  return inv;
}

// Removes J trailing zeros where there are J: x divisible by 10^J iff rotr(x * 5^-J, J) is at
// most (2^32 - 1) / 10^J, and then that is x / 10^J.
template <int J>
VTB_AVX2 void strip_zeros(__m256i& significand, __m256i& exponent) {
  const __m256i product = _mm256_mullo_epi32(significand, VTB_SPLAT32(inverse_pow5(J)));
  const __m256i rotated = _mm256_or_si256(_mm256_srli_epi32(product, J), _mm256_slli_epi32(product, 32 - J));
  const __m256i divisible =
      le_epu32(rotated, VTB_SPLAT32(0xFFFFFFFFU / kPow10[static_cast<std::size_t>(J)]));
  significand = _mm256_blendv_epi8(significand, rotated, divisible);
  exponent = _mm256_sub_epi32(exponent, _mm256_and_si256(divisible, VTB_SPLAT32(-J)));
}

// Decimal digits of 8 values below 10^9: 1 + the number of 10^i (i = 1..8) each reaches
// (cmpgt gives -1; the values are below 2^31, so signed compares are exact).
VTB_AVX2 __m256i digit_count8(__m256i x) {
  __m256i count = VTB_SPLAT32(1);
  count = _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(9)));
  count = _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(99)));
  count = _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(999)));
  count = _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(9999)));
  count = _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(99999)));
  count = _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(999999)));
  count = _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(9999999)));
  return _mm256_sub_epi32(count, _mm256_cmpgt_epi32(x, VTB_SPLAT32(99999999)));
}

VTB_AVX2 __m256i eight_digits4(__m128i x) {  // eight_digits for 4 lanes
  const __m256i v = _mm256_cvtepu32_epi64(x);
  const __m256i high4 = _mm256_srli_epi64(_mm256_mul_epu32(v, VTB_SPLAT64(109951163)), 40);  // / 10^4
  const __m256i low4 = _mm256_sub_epi64(v, _mm256_mul_epu32(high4, VTB_SPLAT64(10000)));
  __m256i w = _mm256_or_si256(high4, _mm256_slli_epi64(low4, 32));
  __m256i q = _mm256_and_si256(_mm256_srli_epi32(_mm256_mullo_epi32(w, VTB_SPLAT32(10486)), 20),
                               VTB_SPLAT32(0x7F));
  w = _mm256_or_si256(q, _mm256_slli_epi32(_mm256_sub_epi32(w, _mm256_mullo_epi32(q, VTB_SPLAT32(100))), 16));
  q = _mm256_and_si256(_mm256_srli_epi16(_mm256_mullo_epi16(w, VTB_SPLAT16(103)), 10), VTB_SPLAT16(0xF));
  w = _mm256_or_si256(q, _mm256_slli_epi16(_mm256_sub_epi16(w, _mm256_mullo_epi16(q, VTB_SPLAT16(10))), 8));
  return _mm256_or_si256(w, VTB_SPLAT32(0x30303030));
}

// Rows of 16 characters for lanes 4H..4H+3: the first digit, the next 8, then '0's.
template <int H>
VTB_AVX2 void store_rows(__m256i top_chars, __m256i low8, std::uint64_t (*rows)[2]) {
  const __m256i rest = eight_digits4(half<H>(low8));
  const __m256i first = _mm256_cvtepu32_epi64(half<H>(top_chars));
  const __m256i lo = _mm256_or_si256(_mm256_slli_epi64(rest, 8), first);
  const __m256i hi = _mm256_or_si256(_mm256_srli_epi64(rest, 56), VTB_SPLAT64(0x3030303030303000ULL));
  const __m256i a = _mm256_unpacklo_epi64(lo, hi);  // rows 0 and 2 of these four
  const __m256i b = _mm256_unpackhi_epi64(lo, hi);  // rows 1 and 3
  _mm256_store_si256(reinterpret_cast<__m256i*>(rows[4 * H]), _mm256_permute2x128_si256(a, b, 0x20));
  _mm256_store_si256(reinterpret_cast<__m256i*>(rows[4 * H + 2]), _mm256_permute2x128_si256(a, b, 0x31));
}

VTB_AVX2 void digits8(const float* in, Batch& out) {
  const __m256i one = VTB_SPLAT32(1);
  const __m256i sign_bits = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(in));
  __m256i bits = _mm256_and_si256(sign_bits, VTB_SPLAT32(0x7FFFFFFF));
  const __m256i special = _mm256_or_si256(_mm256_cmpeq_epi32(bits, _mm256_setzero_si256()),
                                          _mm256_cmpgt_epi32(bits, VTB_SPLAT32(0x7F7FFFFF)));
  bits = _mm256_blendv_epi8(bits, VTB_SPLAT32(0x3F800000), special);  // 1.0f; written by write_special
  const __m256i t = _mm256_and_si256(bits, VTB_SPLAT32(0x7FFFFF));
  const __m256i e = _mm256_srli_epi32(bits, 23);
  const __m256i normal = _mm256_cmpgt_epi32(e, _mm256_setzero_si256());
  const __m256i c = _mm256_or_si256(t, _mm256_and_si256(normal, VTB_SPLAT32(0x800000)));
  const __m256i q = _mm256_sub_epi32(_mm256_max_epi32(e, one), VTB_SPLAT32(150));
  const __m256i power_of_two = _mm256_and_si256(_mm256_cmpeq_epi32(t, _mm256_setzero_si256()), _mm256_cmpgt_epi32(e, one));
  const __m256i kq = _mm256_mullo_epi32(q, VTB_SPLAT32(1262611));
  const __m256i k = _mm256_srai_epi32(_mm256_sub_epi32(kq, _mm256_and_si256(power_of_two, VTB_SPLAT32(524031))), 22);
  const __m256i b = _mm256_srai_epi32(_mm256_mullo_epi32(k, VTB_SPLAT32(-1741647)), 19);  // floor(log2(10^-k))
  const __m256i h = _mm256_add_epi32(_mm256_add_epi32(q, b), VTB_SPLAT32(33));
  const __m256i shift = _mm256_sub_epi32(VTB_SPLAT32(64), h);
  const __m256i shift32 = _mm256_sub_epi32(VTB_SPLAT32(32), shift);
  const __m256i open = _mm256_and_si256(c, one);
  const __m256i cb = _mm256_slli_epi32(c, 2);
  const __m256i cbl = _mm256_add_epi32(_mm256_sub_epi32(cb, VTB_SPLAT32(2)), _mm256_and_si256(power_of_two, one));
  const __m256i cbr = _mm256_add_epi32(cb, VTB_SPLAT32(2));
  const __m256i scale_index = _mm256_sub_epi32(k, VTB_SPLAT32(kMinK));
  __m256i vb0, vbl0, vbr0, vb1, vbl1, vbr1;
  round_half<0>(scale_index, shift, shift32, cb, cbl, cbr, vb0, vbl0, vbr0);
  round_half<1>(scale_index, shift, shift32, cb, cbl, cbr, vb1, vbl1, vbr1);
  const __m256i vb = low_dwords(vb0, vb1);
  const __m256i vbl = low_dwords(vbl0, vbl1);
  const __m256i vbr = low_dwords(vbr0, vbr1);
  // From here on every value is below 2^31, so signed compares are exact.
  const __m256i s = _mm256_srli_epi32(vb, 2);
  const __m256i s10 = mulhi_epu32(s, VTB_SPLAT32(0x1999999A));  // s / 10 for s < 2^30
  const __m256i sp10 = _mm256_mullo_epi32(s10, VTB_SPLAT32(10));
  const __m256i lower = _mm256_add_epi32(vbl, open);
  const __m256i upin = le_epi32(lower, _mm256_slli_epi32(sp10, 2));
  const __m256i wpin = le_epi32(_mm256_add_epi32(_mm256_slli_epi32(_mm256_add_epi32(sp10, VTB_SPLAT32(10)), 2), open), vbr);
  const __m256i s1 = _mm256_add_epi32(s, one);
  const __m256i uin = le_epi32(lower, _mm256_slli_epi32(s, 2));
  const __m256i win = le_epi32(_mm256_add_epi32(_mm256_slli_epi32(s1, 2), open), vbr);
  const __m256i cmp = _mm256_sub_epi32(vb, _mm256_add_epi32(_mm256_slli_epi32(s, 2), VTB_SPLAT32(2)));
  const __m256i s_even = _mm256_cmpeq_epi32(_mm256_and_si256(s, one), _mm256_setzero_si256());
  const __m256i closer_s = _mm256_or_si256(_mm256_cmpgt_epi32(_mm256_setzero_si256(), cmp),
                                           _mm256_and_si256(_mm256_cmpeq_epi32(cmp, _mm256_setzero_si256()), s_even));
  const __m256i pick_s = _mm256_and_si256(uin, _mm256_or_si256(_mm256_xor_si256(win, VTB_SPLAT32(-1)), closer_s));
  const __m256i longer = _mm256_add_epi32(s1, pick_s);  // pick_s is -1 where s is picked
  const __m256i shorter = _mm256_or_si256(upin, wpin);
  const __m256i short_value = _mm256_sub_epi32(_mm256_add_epi32(s10, one), _mm256_and_si256(upin, one));
  __m256i significand = _mm256_blendv_epi8(longer, short_value, shorter);
  __m256i exponent = _mm256_sub_epi32(k, shorter);
  strip_zeros<8>(significand, exponent);
  strip_zeros<4>(significand, exponent);
  strip_zeros<2>(significand, exponent);
  strip_zeros<1>(significand, exponent);
  const __m256i count = digit_count8(significand);
  // Left-align to 9 digits: times 10^(9 - count); the table lookup is a permute (index 8 blended).
  const __m256i scale_digits = _mm256_sub_epi32(VTB_SPLAT32(9), count);
  const __m256i pow10 = _mm256_setr_epi32(1, 10, 100, 1000, 10000, 100000, 1000000, 10000000);
  const __m256i scale = _mm256_blendv_epi8(_mm256_permutevar8x32_epi32(pow10, scale_digits), VTB_SPLAT32(100000000),
                                           _mm256_cmpeq_epi32(scale_digits, VTB_SPLAT32(8)));
  const __m256i nine = _mm256_mullo_epi32(significand, scale);
  const __m256i top = _mm256_srli_epi32(mulhi_epu32(nine, VTB_SPLAT32(1441151881)), 25);  // / 10^8 (2^57 / 10^8)
  const __m256i low8 = _mm256_sub_epi32(nine, _mm256_mullo_epi32(top, VTB_SPLAT32(100000000)));
  _mm256_store_si256(reinterpret_cast<__m256i*>(out.exponent), exponent);
  _mm256_store_si256(reinterpret_cast<__m256i*>(out.count), count);
  // The plain-decimal lanes (fixed notation with a fraction: exponent < 0 and the fixed form no
  // longer than the scientific one) get a shape and a length; the rest go through write_digits.
  const __m256i m = _mm256_add_epi32(count, exponent);
  const __m256i integer_part = _mm256_cmpgt_epi32(m, _mm256_setzero_si256());
  const __m256i fixed_length = _mm256_add_epi32(_mm256_add_epi32(count, one), _mm256_andnot_si256(integer_part, _mm256_sub_epi32(one, m)));
  const __m256i sci_length = _mm256_sub_epi32(_mm256_add_epi32(count, VTB_SPLAT32(4)), _mm256_cmpgt_epi32(count, one));
  const __m256i plain = _mm256_andnot_si256(
      _mm256_or_si256(special, _mm256_cmpgt_epi32(fixed_length, sci_length)),
      _mm256_cmpgt_epi32(_mm256_setzero_si256(), exponent));
  const __m256i negative = _mm256_srli_epi32(sign_bits, 31);
  const __m256i shape = _mm256_add_epi32(_mm256_add_epi32(m, VTB_SPLAT32(3)), _mm256_mullo_epi32(negative, VTB_SPLAT32(13)));
  _mm256_store_si256(reinterpret_cast<__m256i*>(out.shape), _mm256_or_si256(_mm256_and_si256(plain, shape), _mm256_andnot_si256(plain, VTB_SPLAT32(-1))));
  _mm256_store_si256(reinterpret_cast<__m256i*>(out.length), _mm256_add_epi32(fixed_length, negative));
  // Rows of 16 characters: the first digit, the next 8, then '0's.
  const __m256i top_chars = _mm256_add_epi32(top, VTB_SPLAT32('0'));
  store_rows<0>(top_chars, low8, out.rows);
  store_rows<1>(top_chars, low8, out.rows);
}

__attribute__((target("avx2"), always_inline)) inline char* write_lane(char* out, float value, const Batch& batch, int i) {
  const int shape = batch.shape[i];
  if (shape >= 0) [[likely]] {  // one shuffle of the digit row
    const __m128i row = _mm_load_si128(reinterpret_cast<const __m128i*>(batch.rows[i]));
    const auto& tables = kShapeTables;
    const __m128i text = _mm_or_si128(
        _mm_shuffle_epi8(row, _mm_load_si128(reinterpret_cast<const __m128i*>(tables.index[static_cast<std::size_t>(shape)].data()))),
        _mm_load_si128(reinterpret_cast<const __m128i*>(tables.chars[static_cast<std::size_t>(shape)].data())));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out), text);
    return out + batch.length[i];
  }
  const auto bits = std::bit_cast<std::uint32_t>(value);
  if (char* end = write_special(out, bits)) return end;
  return write_digits(out, std::bit_cast<float>(bits & 0x7FFFFFFFU), batch.count[i], batch.exponent[i],
                      DigitText{batch.rows[i][0], batch.rows[i][1]});
}

__attribute__((target("avx2"))) char* write_array_avx2(char* out, std::span<const float> values) {
  *out++ = '[';
  const std::size_t n = values.size();
  Batch batch;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    digits8(values.data() + i, batch);
    for (int j = 0; j < 8; ++j) {
      out = write_lane(out, values[i + static_cast<std::size_t>(j)], batch, j);
      *out++ = ',';
    }
  }
  if (i < n) {
    float tail[8] = {1, 1, 1, 1, 1, 1, 1, 1};
    std::memcpy(tail, values.data() + i, (n - i) * sizeof(float));
    digits8(tail, batch);
    for (int j = 0; i + static_cast<std::size_t>(j) < n; ++j) {
      out = write_lane(out, tail[j], batch, j);
      *out++ = ',';
    }
  }
  if (n > 0) --out;  // the comma after the last element
  *out++ = ']';
  return out;
}

// Unsigned integers: eight below 10^8 at a time (digits and counts in vectors); a batch with a
// larger one goes the scalar way.
__attribute__((target("avx2"))) char* write_uint_array_avx2(char* out, std::span<const std::uint32_t> values) {
  *out++ = '[';
  const std::size_t n = values.size();
  alignas(32) std::int32_t count[8];
  alignas(32) std::uint64_t text[8];
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(values.data() + i));
    const __m256i limit = VTB_SPLAT32(99999999);
    if (_mm256_movemask_epi8(_mm256_cmpeq_epi32(_mm256_max_epu32(v, limit), limit)) != -1) {
      for (std::size_t j = 0; j < 8; ++j) {
        out = write_uint_scalar(out, values[i + j]);
        *out++ = ',';
      }
      continue;
    }
    const __m256i c = digit_count8(v);  // all below 10^8
    _mm256_store_si256(reinterpret_cast<__m256i*>(count), c);
    _mm256_store_si256(reinterpret_cast<__m256i*>(text), eight_digits4(_mm256_castsi256_si128(v)));
    _mm256_store_si256(reinterpret_cast<__m256i*>(text + 4), eight_digits4(_mm256_extracti128_si256(v, 1)));
    for (std::size_t j = 0; j < 8; ++j) {
      const std::uint64_t digits = text[j] >> (8 * (8 - count[j]));
      std::memcpy(out, &digits, 8);
      out += count[j];
      *out++ = ',';
    }
  }
  for (; i < n; ++i) {
    out = write_uint_scalar(out, values[i]);
    *out++ = ',';
  }
  if (n > 0) --out;  // the comma after the last element
  *out++ = ']';
  return out;
}

bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2") != 0;
  return has;
}
#endif

}  // namespace

Decimal shortest(float value) { return shortest_bits(std::bit_cast<std::uint32_t>(value) & 0x7FFFFFFFU); }

char* write_float(char* out, float value) { return write_float_scalar(out, value); }

bool available(Isa isa) {
  switch (isa) {
    case Isa::kScalar:
      return true;
    case Isa::kAvx2:
#if VTB_FLOAT_TEXT_AVX2
      return cpu_has_avx2();
#else
      return false;
#endif
  }
  return false;
}

Isa best_isa() { return available(Isa::kAvx2) ? Isa::kAvx2 : Isa::kScalar; }

namespace {

// Runs the kernel for `isa`; kAvx2 where it is not available is a caller's mistake.
template <typename T>
char* dispatch(Isa isa, const char* what, char* out, std::span<const T> values, char* (*scalar)(char*, std::span<const T>),
               [[maybe_unused]] char* (*avx2)(char*, std::span<const T>)) {
  if (isa == Isa::kAvx2) {
    if (!available(Isa::kAvx2)) throw std::invalid_argument(std::string(what) + ": no AVX2 on this CPU or in this build");
#if VTB_FLOAT_TEXT_AVX2
    return avx2(out, values);
#endif
  }
  return scalar(out, values);
}

#if !VTB_FLOAT_TEXT_AVX2
constexpr auto write_array_avx2 = write_array_scalar;
constexpr auto write_uint_array_avx2 = write_uint_array_scalar;
#endif

}  // namespace

char* write_array(char* out, std::span<const float> values, Isa isa) {
  return dispatch<float>(isa, "float_text::write_array", out, values, write_array_scalar, write_array_avx2);
}

char* write_array(char* out, std::span<const float> values) {
  static const Isa isa = best_isa();
  return write_array(out, values, isa);
}

char* write_uint(char* out, std::uint32_t value) { return write_uint_scalar(out, value); }

char* write_uint_array(char* out, std::span<const std::uint32_t> values, Isa isa) {
  return dispatch<std::uint32_t>(isa, "float_text::write_uint_array", out, values, write_uint_array_scalar,
                                 write_uint_array_avx2);
}

char* write_uint_array(char* out, std::span<const std::uint32_t> values) {
  static const Isa isa = best_isa();
  return write_uint_array(out, values, isa);
}

}  // namespace vtb::record::float_text
