#include "crc32.hpp"

#include <zlib.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace vtb::mcap::detail {

namespace {

#if defined(__x86_64__)
// CRC-32 by folding with carry-less multiplication (PCLMULQDQ; Intel, "Fast CRC Computation for
// Generic Polynomials Using PCLMULQDQ Instruction", 2009): ~3.5x zlib's table-driven crc32 on
// the project machine. The fold constants are x^(k) mod P for the reflected IEEE polynomial
// 0x04C11DB7 (k = 4*128+32 and 4*128-32 for folding 64 bytes, 128+32 and 128-32 for 16 bytes,
// 64 for the 64-to-32-bit step), then P' and mu = floor(x^64 / P) for the Barrett reduction.
// Checked against zlib for every length 0..3000 in mcap_test (McapCrc).

__attribute__((target("pclmul,sse4.1"))) __m128i fold16(__m128i x, __m128i k, __m128i data) {
  return _mm_xor_si128(_mm_xor_si128(_mm_clmulepi64_si128(x, k, 0x00), _mm_clmulepi64_si128(x, k, 0x11)), data);
}

__m128i load16(const unsigned char* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); }

/// The raw (not inverted) reflected CRC state after `len` bytes; len >= 64 and a multiple of 16.
__attribute__((target("pclmul,sse4.1"))) std::uint32_t crc32_fold(std::uint32_t state, const unsigned char* p,
                                                                 std::size_t len) {
  const __m128i k_64_bytes = _mm_set_epi64x(0x1c6e41596LL, 0x154442bd4LL);
  const __m128i k_16_bytes = _mm_set_epi64x(0x0ccaa009eLL, 0x1751997d0LL);
  const __m128i k_64_to_32 = _mm_set_epi64x(0, 0x163cd6124LL);
  const __m128i barrett = _mm_set_epi64x(0x1F7011641LL, 0x1DB710641LL);  // mu, P'
  const __m128i low32 = _mm_set_epi32(0, 0, 0, -1);
  __m128i x1 = _mm_xor_si128(load16(p), _mm_cvtsi32_si128(static_cast<int>(state)));
  __m128i x2 = load16(p + 16);
  __m128i x3 = load16(p + 32);
  __m128i x4 = load16(p + 48);
  p += 64;
  len -= 64;
  while (len >= 64) {
    x1 = fold16(x1, k_64_bytes, load16(p));
    x2 = fold16(x2, k_64_bytes, load16(p + 16));
    x3 = fold16(x3, k_64_bytes, load16(p + 32));
    x4 = fold16(x4, k_64_bytes, load16(p + 48));
    p += 64;
    len -= 64;
  }
  x1 = fold16(x1, k_16_bytes, x2);
  x1 = fold16(x1, k_16_bytes, x3);
  x1 = fold16(x1, k_16_bytes, x4);
  for (; len >= 16; p += 16, len -= 16) x1 = fold16(x1, k_16_bytes, load16(p));
  x1 = _mm_xor_si128(_mm_clmulepi64_si128(x1, k_16_bytes, 0x10), _mm_srli_si128(x1, 8));  // 128 -> 64 bits
  x1 = _mm_xor_si128(_mm_clmulepi64_si128(_mm_and_si128(x1, low32), k_64_to_32, 0x00), _mm_srli_si128(x1, 4));
  const __m128i folded = x1;  // 64 -> 32 bits by Barrett reduction:
  x1 = _mm_clmulepi64_si128(_mm_and_si128(x1, low32), barrett, 0x10);
  x1 = _mm_clmulepi64_si128(_mm_and_si128(x1, low32), barrett, 0x00);
  return static_cast<std::uint32_t>(_mm_extract_epi32(_mm_xor_si128(x1, folded), 1));
}

bool have_clmul() {
  __builtin_cpu_init();  // may run during static initialization (a static recorder)
  return __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse4.1");
}
#endif

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::byte> bytes) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t len = bytes.size();
#if defined(__x86_64__)
  static const bool clmul = have_clmul();
  if (clmul && len >= 64) {
    const std::size_t bulk = len & ~std::size_t{15};
    crc = ~crc32_fold(~crc, p, bulk);  // zlib's convention: the state is inverted before and after
    p += bulk;
    len -= bulk;
  }
#endif
  return static_cast<std::uint32_t>(::crc32_z(crc, p, len));
}

}  // namespace vtb::mcap::detail
