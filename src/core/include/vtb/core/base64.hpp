#pragma once
// Base64 (RFC 4648, standard alphabet, with padding): binary data inside JSON messages
// (Foxglove point clouds and images, vtb.Image) and data: URIs in HTML reports.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vtb {

[[nodiscard]] std::string base64_encode(std::span<const std::uint8_t> bytes);
/// Appends the encoding of `bytes` to `out` (no intermediate string: for megabyte images).
void base64_append(std::span<const std::uint8_t> bytes, std::string& out);
/// Decodes padded standard base64 (no whitespace); throws vtb::InputError naming the offset of
/// the first bad character, or a length that is not a multiple of 4.
[[nodiscard]] std::vector<std::uint8_t> base64_decode(std::string_view text);

}  // namespace vtb
