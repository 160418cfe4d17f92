#pragma once
// Internal: bounds-checked parsing of MCAP record contents, and the errors of every reader
// (which name the file and the byte offset).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "vtb/mcap/records.hpp"

namespace vtb::mcap::detail {

/// Where parsing happens, so that errors can name the file and the byte offset.
struct ParseContext {
  std::string_view file;                    ///< Path (or a name for in-memory data).
  std::optional<std::uint64_t> chunk_offset; ///< Set while parsing decompressed chunk records.
};

/// The suggestion for errors that a truncated file causes.
inline constexpr const char* kRecoverHint =
    "the file may be truncated; vtb::mcap::recover() salvages every complete chunk";

/// Throws vtb::InputError: "<file>: error: corrupt MCAP data: <what> (at byte offset N[ ...])".
[[noreturn]] void fail(const ParseContext& context, std::uint64_t offset, std::string_view what,
                       std::string suggestion = {});

/// Parses one record's content. `content_offset` is where the content starts (for errors).
/// Unknown opcodes become UnknownRecord. A Chunk keeps its compressed `records`.
/// `validate_crcs` controls the attachment CRC check (chunk CRCs are checked when expanding).
[[nodiscard]] Record parse_record(std::uint8_t opcode, std::span<const std::byte> content,
                                  std::uint64_t content_offset, const ParseContext& context,
                                  bool validate_crcs);

/// Reads a little-endian integer from the first (up to 8) bytes.
[[nodiscard]] std::uint64_t load_le(std::span<const std::byte> bytes);

}  // namespace vtb::mcap::detail
