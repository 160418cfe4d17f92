#pragma once
// Internal: lengths the MCAP format fixes (https://mcap.dev/spec, major version 0).

#include <cstdint>

namespace vtb::mcap::detail {

/// Length of the opcode + content-length prefix of every record.
inline constexpr std::uint64_t kRecordPrefixLength = 9;
/// Length of a whole Footer record (prefix + 8 + 8 + 4).
inline constexpr std::uint64_t kFooterRecordLength = kRecordPrefixLength + 20;
/// Length of a whole DataEnd record (prefix + 4).
inline constexpr std::uint64_t kDataEndRecordLength = kRecordPrefixLength + 4;

}  // namespace vtb::mcap::detail
