#pragma once
// Internal: chunk compression ("zstd" frames via libzstd, "lz4" frames via lz4frame.h).

#include <cstdint>
#include <span>
#include <string_view>

#include "parse.hpp"
#include "vtb/mcap/records.hpp"

namespace vtb::mcap::detail {

/// Compresses `input`; `level` 0 means the library's default level (lz4: negative levels are
/// lz4's "acceleration" factors, faster and less compact).
[[nodiscard]] ByteBuffer compress(Compression compression, int level, std::span<const std::byte> input);
/// Compresses `input` into `out`, which is grown as needed but never shrunk (so that a buffer
/// reused from chunk to chunk is neither reallocated nor cleared); returns the compressed size,
/// i.e. the number of leading bytes of `out` that hold the result. Not for Compression::kNone.
[[nodiscard]] std::size_t compress_into(Compression compression, int level, std::span<const std::byte> input,
                                        ByteBuffer& out);

/// Decompresses the records of a chunk whose Chunk record starts at `chunk_offset`. The output must
/// be exactly `uncompressed_size` bytes; it grows with the data actually produced (never allocated
/// up front from the stated size) and never beyond min(uncompressed_size, max_bytes).
/// Throws vtb::InputError for unknown compressions, corrupt streams and size mismatches.
[[nodiscard]] ByteBuffer decompress(std::string_view compression, std::span<const std::byte> input,
                                    std::uint64_t uncompressed_size, std::uint64_t max_bytes,
                                    const ParseContext& context, std::uint64_t chunk_offset);

/// Whether `name` is a compression this library can read.
[[nodiscard]] bool is_supported_compression(std::string_view name);

}  // namespace vtb::mcap::detail
