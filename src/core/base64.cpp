#include "vtb/core/base64.hpp"

#include <fmt/format.h>

#include <array>

#include "vtb/core/error.hpp"

namespace vtb {

namespace {
constexpr char kTable[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

constexpr std::array<std::int8_t, 256> decode_table() {
  std::array<std::int8_t, 256> t{};
  for (auto& v : t) v = -1;
  for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(kTable[i])] = static_cast<std::int8_t>(i);
  return t;
}
constexpr std::array<std::int8_t, 256> kDecode = decode_table();
}  // namespace

void base64_append(std::span<const std::uint8_t> bytes, std::string& out) {
  const std::size_t start = out.size();
  out.resize(start + (bytes.size() + 2) / 3 * 4);
  char* p = out.data() + start;
  const std::size_t n = bytes.size();
  std::size_t i = 0;
  for (; i + 3 <= n; i += 3) {
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (std::uint32_t{bytes[i + 1]} << 8) | bytes[i + 2];
    *p++ = kTable[(v >> 18) & 63];
    *p++ = kTable[(v >> 12) & 63];
    *p++ = kTable[(v >> 6) & 63];
    *p++ = kTable[v & 63];
  }
  if (i < n) {
    const std::uint32_t b1 = i + 1 < n ? bytes[i + 1] : 0;
    const std::uint32_t v = (std::uint32_t{bytes[i]} << 16) | (b1 << 8);
    *p++ = kTable[(v >> 18) & 63];
    *p++ = kTable[(v >> 12) & 63];
    *p++ = i + 1 < n ? kTable[(v >> 6) & 63] : '=';
    *p++ = '=';
  }
}

std::string base64_encode(std::span<const std::uint8_t> bytes) {
  std::string out;
  base64_append(bytes, out);
  return out;
}

std::vector<std::uint8_t> base64_decode(std::string_view text) {
  if (text.size() % 4 != 0) {
    throw InputError(fmt::format("base64 text of {} characters is not a multiple of 4 long", text.size()));
  }
  std::size_t padding = 0;
  if (!text.empty() && text.back() == '=') padding = text.size() >= 2 && text[text.size() - 2] == '=' ? 2 : 1;
  std::vector<std::uint8_t> out(text.size() / 4 * 3 - padding);
  const auto value = [&](std::size_t k) -> std::uint32_t {
    const std::int8_t v = kDecode[static_cast<unsigned char>(text[k])];
    if (v < 0) throw InputError(fmt::format("bad base64 character at offset {}", k));
    return static_cast<std::uint32_t>(v);
  };
  std::size_t o = 0;
  for (std::size_t k = 0; k < text.size(); k += 4) {
    const bool last = k + 4 == text.size();
    const std::size_t pad = last ? padding : 0;
    const std::uint32_t v = (value(k) << 18) | (value(k + 1) << 12) | (pad < 2 ? value(k + 2) << 6 : 0U) |
                            (pad < 1 ? value(k + 3) : 0U);
    out[o++] = static_cast<std::uint8_t>(v >> 16);
    if (pad < 2) out[o++] = static_cast<std::uint8_t>(v >> 8);
    if (pad < 1) out[o++] = static_cast<std::uint8_t>(v);
  }
  return out;
}

}  // namespace vtb
