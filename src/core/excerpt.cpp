#include "vtb/core/excerpt.hpp"

#include <fmt/format.h>

namespace vtb {

namespace {

/// Length of the valid UTF-8 sequence starting at `i`, or 0 if the bytes there are not one.
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  if (b < 0x80) return 1;
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if ((b & 0xE0) == 0xC0) {
    n = 2;
    cp = b & 0x1F;
  } else if ((b & 0xF0) == 0xE0) {
    n = 3;
    cp = b & 0x0F;
  } else if ((b & 0xF8) == 0xF0) {
    n = 4;
    cp = b & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto c = static_cast<unsigned char>(s[i + k]);
    if ((c & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (c & 0x3F);
  }
  const bool overlong = (n == 2 && cp < 0x80) || (n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000);
  if (overlong || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

}  // namespace

bool is_valid_utf8(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t n = utf8_length(text, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

namespace {

/// The escaped first `max_bytes` bytes of `text` (at a character boundary); `cut` says whether
/// anything was left out.
std::string escaped_prefix(std::string_view text, std::size_t max_bytes, bool& cut) {
  std::string out;
  std::size_t i = 0;
  while (i < text.size() && i < max_bytes) {
    const auto b = static_cast<unsigned char>(text[i]);
    const std::size_t n = utf8_length(text, i);
    if (n == 0) {
      out += fmt::format("\\x{:02x}", b);
      ++i;
      continue;
    }
    if (n > 1) {
      if (i + n > max_bytes) break;  // do not cut a character
      out.append(text.substr(i, n));
      i += n;
      continue;
    }
    switch (b) {
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '\\': out += "\\\\"; break;
      case '\'': out += "\\'"; break;
      default:
        if (b < 0x20 || b == 0x7F) {
          out += fmt::format("\\x{:02x}", b);
        } else {
          out.push_back(static_cast<char>(b));
        }
    }
    ++i;
  }
  cut = i < text.size();
  return out;
}

}  // namespace

std::string escape_excerpt(std::string_view text, std::size_t max_bytes) {
  bool cut = false;
  std::string out = escaped_prefix(text, max_bytes, cut);
  if (cut) out += fmt::format("… ({} bytes)", text.size());
  return out;
}

std::string quote_excerpt(std::string_view text, std::size_t max_bytes) {
  bool cut = false;
  std::string out = "'";
  out += escaped_prefix(text, max_bytes, cut);
  out += "'";
  if (cut) out += fmt::format("… ({} bytes)", text.size());  // outside the quotes: not part of the text
  return out;
}

}  // namespace vtb
