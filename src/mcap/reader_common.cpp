#include "reader_common.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "compression.hpp"
#include "crc32.hpp"
#include "layout.hpp"
#include "vtb/core/error.hpp"

namespace vtb::mcap {

void ReaderOptions::validate() const {
  if (max_record_bytes < 1024) {
    throw InputError(fmt::format("ReaderOptions::max_record_bytes is {}; it must be at least 1024", max_record_bytes));
  }
}

}  // namespace vtb::mcap

namespace vtb::mcap::detail {

void check_leading_magic(ByteSource& source, const ParseContext& context) {
  const std::uint64_t size = source.size();
  if (size == 0) fail(context, 0, "the file is empty (0 bytes); it is not an MCAP file");
  if (size < kMagic.size()) {
    fail(context, 0, fmt::format("the file is only {} bytes long; it is not an MCAP file", size));
  }
  ByteBuffer magic(kMagic.size());
  source.read(0, magic);
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
    fail(context, 0, "bad magic: this is not an MCAP file (or not MCAP version 0)");
  }
}

std::vector<ChunkRecord> expand_chunk(const Chunk& chunk, std::uint64_t chunk_offset, const ReaderOptions& options,
                                      std::string_view file) {
  const ParseContext file_context{file, std::nullopt};
  const ByteBuffer data = decompress(chunk.compression, chunk.records, chunk.uncompressed_size,
                                     options.max_record_bytes, file_context, chunk_offset);
  if (options.validate_crcs && chunk.uncompressed_crc != 0) {
    const std::uint32_t actual = crc32(data);
    if (actual != chunk.uncompressed_crc) {
      fail(file_context, chunk_offset,
           fmt::format("Chunk: CRC mismatch (file says 0x{:08X}, records have 0x{:08X})", chunk.uncompressed_crc,
                       actual));
    }
  }
  const ParseContext context{file, chunk_offset};
  std::vector<ChunkRecord> records;
  std::size_t pos = 0;
  while (pos < data.size()) {
    const std::size_t left = data.size() - pos;
    if (left < kRecordPrefixLength) {
      fail(context, pos, fmt::format("incomplete record prefix ({} bytes left in the chunk)", left));
    }
    const auto opcode = std::to_integer<std::uint8_t>(data[pos]);
    const std::uint64_t length = load_le(std::span<const std::byte>(data).subspan(pos + 1, 8));
    if (length > left - kRecordPrefixLength) {
      fail(context, pos,
           fmt::format("{} record of content length {} extends past the end of the chunk records ({} bytes left)",
                       opcode_name(opcode), length, left - kRecordPrefixLength));
    }
    const auto content = std::span<const std::byte>(data).subspan(pos + kRecordPrefixLength,
                                                                  static_cast<std::size_t>(length));
    switch (static_cast<Opcode>(opcode)) {
      case Opcode::kSchema:
      case Opcode::kChannel:
      case Opcode::kMessage:
        records.push_back(
            {pos, parse_record(opcode, content, pos + kRecordPrefixLength, context, options.validate_crcs)});
        break;
      default:
        if (opcode == 0) fail(context, pos, "invalid record opcode 0x00 (zeroed or overwritten bytes)");
        if (opcode >= static_cast<std::uint8_t>(Opcode::kHeader) &&
            opcode <= static_cast<std::uint8_t>(Opcode::kDataEnd)) {
          fail(context, pos, fmt::format("a {} record is not allowed inside a chunk", opcode_name(opcode)));
        }
        break;  // unknown opcode: skipped, as the specification requires
    }
    pos += kRecordPrefixLength + static_cast<std::size_t>(length);
  }
  return records;
}

}  // namespace vtb::mcap::detail
