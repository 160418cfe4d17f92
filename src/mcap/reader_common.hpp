#pragma once
// Internal: what the indexed and the stream reader share: the check of a file's first bytes and
// the expansion of a chunk into the records inside it.

#include <cstdint>
#include <string_view>
#include <vector>

#include "byte_source.hpp"
#include "parse.hpp"
#include "vtb/mcap/reader.hpp"

namespace vtb::mcap::detail {

/// Throws vtb::InputError unless `source` starts with the MCAP magic (an empty file, one shorter
/// than the magic and one with other bytes each have their message).
void check_leading_magic(ByteSource& source, const ParseContext& context);

/// A Schema, Channel or Message record from inside a chunk, with its offset in the chunk's
/// uncompressed records.
struct ChunkRecord {
  std::uint64_t offset_in_chunk = 0;
  Record record;
};

/// Decompresses a chunk (whose record starts at `chunk_offset` of `file`), checks its CRC and
/// parses the records inside. Unknown opcodes are skipped; records that do not belong in a chunk
/// are errors.
[[nodiscard]] std::vector<ChunkRecord> expand_chunk(const Chunk& chunk, std::uint64_t chunk_offset,
                                                    const ReaderOptions& options, std::string_view file);

}  // namespace vtb::mcap::detail
