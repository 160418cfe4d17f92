#pragma once
// Internal: CRC32 (IEEE 802.3 polynomial, as zlib computes it) of the chunk, attachment, summary
// and data-section checksums.

#include <cstddef>
#include <cstdint>
#include <span>

namespace vtb::mcap::detail {

/// Continues the CRC `crc` (0 to start) over `bytes`.
[[nodiscard]] std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::byte> bytes);
[[nodiscard]] inline std::uint32_t crc32(std::span<const std::byte> bytes) { return crc32_update(0, bytes); }

}  // namespace vtb::mcap::detail
