#pragma once
// Base64 (RFC 4648, standard alphabet, with padding): binary data inside JSON messages
// (Foxglove point clouds) and data: URIs in HTML reports.

#include <cstdint>
#include <span>
#include <string>

namespace vtb {

[[nodiscard]] std::string base64_encode(std::span<const std::uint8_t> bytes);

}  // namespace vtb
