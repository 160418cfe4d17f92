#include "mcap_io.hpp"

#include <zlib.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "vtb/core/error.hpp"

namespace vtb::mcap {

std::string opcode_name(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader: return "Header";
    case Opcode::kFooter: return "Footer";
    case Opcode::kSchema: return "Schema";
    case Opcode::kChannel: return "Channel";
    case Opcode::kMessage: return "Message";
    case Opcode::kChunk: return "Chunk";
    case Opcode::kMessageIndex: return "MessageIndex";
    case Opcode::kChunkIndex: return "ChunkIndex";
    case Opcode::kAttachment: return "Attachment";
    case Opcode::kAttachmentIndex: return "AttachmentIndex";
    case Opcode::kStatistics: return "Statistics";
    case Opcode::kMetadata: return "Metadata";
    case Opcode::kMetadataIndex: return "MetadataIndex";
    case Opcode::kSummaryOffset: return "SummaryOffset";
    case Opcode::kDataEnd: return "DataEnd";
  }
  return fmt::format("Unknown(0x{:02X})", opcode);
}

std::string_view compression_name(Compression compression) {
  switch (compression) {
    case Compression::kNone: return "";
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
  }
  return "";
}

}  // namespace vtb::mcap

namespace vtb::mcap::detail {

// ---- CRC32 ---------------------------------------------------------------------------------------

namespace {

#if defined(__x86_64__)
// CRC-32 by folding with carry-less multiplication (PCLMULQDQ; Intel, "Fast CRC Computation for
// Generic Polynomials Using PCLMULQDQ Instruction", 2009): ~3.5x zlib's table-driven crc32 on
// the project machine. The fold constants are x^(k) mod P for the reflected IEEE polynomial
// 0x04C11DB7 (k = 4*128+32 and 4*128-32 for folding 64 bytes, 128+32 and 128-32 for 16 bytes,
// 64 for the 64-to-32-bit step), then P' and mu = floor(x^64 / P) for the Barrett reduction.
// Checked against zlib for every length 0..3000 in mcap_test (McapCrc).

__attribute__((target("pclmul,sse4.1"))) __m128i fold16(__m128i x, __m128i k, __m128i data) {
  return _mm_xor_si128(_mm_xor_si128(_mm_clmulepi64_si128(x, k, 0x00), _mm_clmulepi64_si128(x, k, 0x11)), data);
}

__m128i load16(const unsigned char* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); }

/// The raw (not inverted) reflected CRC state after `len` bytes; len >= 64 and a multiple of 16.
__attribute__((target("pclmul,sse4.1"))) std::uint32_t crc32_fold(std::uint32_t state, const unsigned char* p,
                                                                 std::size_t len) {
  const __m128i k_64_bytes = _mm_set_epi64x(0x1c6e41596LL, 0x154442bd4LL);
  const __m128i k_16_bytes = _mm_set_epi64x(0x0ccaa009eLL, 0x1751997d0LL);
  const __m128i k_64_to_32 = _mm_set_epi64x(0, 0x163cd6124LL);
  const __m128i barrett = _mm_set_epi64x(0x1F7011641LL, 0x1DB710641LL);  // mu, P'
  const __m128i low32 = _mm_set_epi32(0, 0, 0, -1);
  __m128i x1 = _mm_xor_si128(load16(p), _mm_cvtsi32_si128(static_cast<int>(state)));
  __m128i x2 = load16(p + 16);
  __m128i x3 = load16(p + 32);
  __m128i x4 = load16(p + 48);
  p += 64;
  len -= 64;
  while (len >= 64) {
    x1 = fold16(x1, k_64_bytes, load16(p));
    x2 = fold16(x2, k_64_bytes, load16(p + 16));
    x3 = fold16(x3, k_64_bytes, load16(p + 32));
    x4 = fold16(x4, k_64_bytes, load16(p + 48));
    p += 64;
    len -= 64;
  }
  x1 = fold16(x1, k_16_bytes, x2);
  x1 = fold16(x1, k_16_bytes, x3);
  x1 = fold16(x1, k_16_bytes, x4);
  for (; len >= 16; p += 16, len -= 16) x1 = fold16(x1, k_16_bytes, load16(p));
  x1 = _mm_xor_si128(_mm_clmulepi64_si128(x1, k_16_bytes, 0x10), _mm_srli_si128(x1, 8));  // 128 -> 64 bits
  x1 = _mm_xor_si128(_mm_clmulepi64_si128(_mm_and_si128(x1, low32), k_64_to_32, 0x00), _mm_srli_si128(x1, 4));
  const __m128i folded = x1;  // 64 -> 32 bits by Barrett reduction:
  x1 = _mm_clmulepi64_si128(_mm_and_si128(x1, low32), barrett, 0x10);
  x1 = _mm_clmulepi64_si128(_mm_and_si128(x1, low32), barrett, 0x00);
  return static_cast<std::uint32_t>(_mm_extract_epi32(_mm_xor_si128(x1, folded), 1));
}

bool have_clmul() {
  __builtin_cpu_init();  // may run during static initialization (a static recorder)
  return __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse4.1");
}
#endif

}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::byte> bytes) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t len = bytes.size();
#if defined(__x86_64__)
  static const bool clmul = have_clmul();
  if (clmul && len >= 64) {
    const std::size_t bulk = len & ~std::size_t{15};
    crc = ~crc32_fold(~crc, p, bulk);  // zlib's convention: the state is inverted before and after
    p += bulk;
    len -= bulk;
  }
#endif
  return static_cast<std::uint32_t>(::crc32_z(crc, p, len));
}

// ---- Errors --------------------------------------------------------------------------------------

void fail(const ParseContext& context, std::uint64_t offset, std::string_view what, std::string suggestion) {
  std::string message;
  if (context.chunk_offset) {
    message = fmt::format("corrupt MCAP data: {} (at byte offset {} of the decompressed records of the "
                          "chunk at byte offset {})",
                          what, offset, *context.chunk_offset);
  } else {
    message = fmt::format("corrupt MCAP data: {} (at byte offset {})", what, offset);
  }
  throw InputError(std::move(message), SourceLocation{std::string(context.file), 0, 0}, std::move(suggestion));
}

// ---- Serialization -------------------------------------------------------------------------------

void ByteWriter::fixed(std::uint64_t value, int width) {
  for (int i = 0; i < width; ++i) {
    out_.push_back(static_cast<std::byte>((value >> (8 * i)) & 0xFFU));
  }
}

void ByteWriter::string(std::string_view text) {
  u32(static_cast<std::uint32_t>(text.size()));
  const auto* begin = reinterpret_cast<const std::byte*>(text.data());
  out_.insert(out_.end(), begin, begin + text.size());
}

void ByteWriter::string_map(const KeyValueMap& map) {
  const std::size_t length_at = out_.size();
  u32(0);
  for (const auto& [key, value] : map) {
    string(key);
    string(value);
  }
  const std::uint64_t length = out_.size() - length_at - 4;
  for (int i = 0; i < 4; ++i) out_[length_at + static_cast<std::size_t>(i)] = static_cast<std::byte>((length >> (8 * i)) & 0xFFU);
}

void ByteWriter::id_offset_map(const std::map<std::uint16_t, std::uint64_t>& map) {
  u32(static_cast<std::uint32_t>(map.size() * (2 + 8)));
  for (const auto& [id, offset] : map) {
    u16(id);
    u64(offset);
  }
}

std::size_t ByteWriter::begin_record(Opcode opcode) {
  const std::size_t mark = out_.size();
  u8(static_cast<std::uint8_t>(opcode));
  u64(0);
  return mark;
}

void ByteWriter::end_record(std::size_t mark) {
  const std::uint64_t length = out_.size() - mark - kRecordPrefixLength;
  for (int i = 0; i < 8; ++i) out_[mark + 1 + static_cast<std::size_t>(i)] = static_cast<std::byte>((length >> (8 * i)) & 0xFFU);
}

void append_record(ByteBuffer& out, const Header& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kHeader);
  w.string(record.profile);
  w.string(record.library);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const Footer& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kFooter);
  w.u64(record.summary_start);
  w.u64(record.summary_offset_start);
  w.u32(record.summary_crc);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const Schema& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kSchema);
  w.u16(record.id);
  w.string(record.name);
  w.string(record.encoding);
  w.u32(static_cast<std::uint32_t>(record.data.size()));
  w.bytes(record.data);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const Channel& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kChannel);
  w.u16(record.id);
  w.u16(record.schema_id);
  w.string(record.topic);
  w.string(record.message_encoding);
  w.string_map(record.metadata);
  w.end_record(mark);
}

void append_message(ByteBuffer& out, ChannelId channel_id, std::uint32_t sequence, Timestamp log_time,
                    Timestamp publish_time, std::span<const std::byte> data) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kMessage);
  w.u16(channel_id);
  w.u32(sequence);
  w.u64(log_time);
  w.u64(publish_time);
  w.bytes(data);
  w.end_record(mark);
}

void append_chunk_prefix(ByteBuffer& out, const Chunk& header, std::uint64_t compressed_size) {
  ByteWriter w(out);
  w.u8(static_cast<std::uint8_t>(Opcode::kChunk));
  w.u64(8 + 8 + 8 + 4 + 4 + header.compression.size() + 8 + compressed_size);  // content length
  w.u64(header.message_start_time);
  w.u64(header.message_end_time);
  w.u64(header.uncompressed_size);
  w.u32(header.uncompressed_crc);
  w.string(header.compression);
  w.u64(compressed_size);
}

void append_chunk(ByteBuffer& out, const Chunk& header, std::span<const std::byte> compressed_records) {
  append_chunk_prefix(out, header, compressed_records.size());
  out.insert(out.end(), compressed_records.begin(), compressed_records.end());
}

void append_record(ByteBuffer& out, const MessageIndex& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kMessageIndex);
  w.u16(record.channel_id);
  w.u32(static_cast<std::uint32_t>(record.records.size() * 16));
  for (const auto& entry : record.records) {
    w.u64(entry.log_time);
    w.u64(entry.offset);
  }
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const ChunkIndex& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kChunkIndex);
  w.u64(record.message_start_time);
  w.u64(record.message_end_time);
  w.u64(record.chunk_start_offset);
  w.u64(record.chunk_length);
  w.id_offset_map(record.message_index_offsets);
  w.u64(record.message_index_length);
  w.string(record.compression);
  w.u64(record.compressed_size);
  w.u64(record.uncompressed_size);
  w.end_record(mark);
}

std::uint32_t append_attachment(ByteBuffer& out, const Attachment& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kAttachment);
  w.u64(record.log_time);
  w.u64(record.create_time);
  w.string(record.name);
  w.string(record.media_type);
  w.u64(record.data.size());
  w.bytes(record.data);
  const std::span<const std::byte> covered(out.data() + mark + kRecordPrefixLength,
                                           out.size() - mark - kRecordPrefixLength);
  const std::uint32_t crc = crc32(covered);
  w.u32(crc);
  w.end_record(mark);
  return crc;
}

void append_record(ByteBuffer& out, const AttachmentIndex& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kAttachmentIndex);
  w.u64(record.offset);
  w.u64(record.length);
  w.u64(record.log_time);
  w.u64(record.create_time);
  w.u64(record.data_size);
  w.string(record.name);
  w.string(record.media_type);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const Statistics& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kStatistics);
  w.u64(record.message_count);
  w.u16(record.schema_count);
  w.u32(record.channel_count);
  w.u32(record.attachment_count);
  w.u32(record.metadata_count);
  w.u32(record.chunk_count);
  w.u64(record.message_start_time);
  w.u64(record.message_end_time);
  w.id_offset_map(record.channel_message_counts);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const Metadata& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kMetadata);
  w.string(record.name);
  w.string_map(record.metadata);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const MetadataIndex& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kMetadataIndex);
  w.u64(record.offset);
  w.u64(record.length);
  w.string(record.name);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const SummaryOffset& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kSummaryOffset);
  w.u8(record.group_opcode);
  w.u64(record.group_start);
  w.u64(record.group_length);
  w.end_record(mark);
}

void append_record(ByteBuffer& out, const DataEnd& record) {
  ByteWriter w(out);
  const auto mark = w.begin_record(Opcode::kDataEnd);
  w.u32(record.data_section_crc);
  w.end_record(mark);
}

// ---- Parsing -------------------------------------------------------------------------------------

std::uint64_t load_le(std::span<const std::byte> bytes) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < bytes.size() && i < 8; ++i) {
    value |= static_cast<std::uint64_t>(std::to_integer<std::uint8_t>(bytes[i])) << (8 * i);
  }
  return value;
}

namespace {

/// Bounds-checked reading of one record's content. Every length is checked against the bytes that
/// remain before anything is allocated.
class Cursor {
 public:
  Cursor(std::span<const std::byte> bytes, std::uint64_t base_offset, const ParseContext& context,
         std::string_view record)
      : bytes_(bytes), base_(base_offset), context_(context), record_(record) {}

  std::uint8_t u8(std::string_view field) { return static_cast<std::uint8_t>(fixed(1, field)); }
  std::uint16_t u16(std::string_view field) { return static_cast<std::uint16_t>(fixed(2, field)); }
  std::uint32_t u32(std::string_view field) { return static_cast<std::uint32_t>(fixed(4, field)); }
  std::uint64_t u64(std::string_view field) { return fixed(8, field); }

  std::span<const std::byte> take(std::uint64_t length, std::string_view field) {
    need(length, field);
    auto part = bytes_.subspan(pos_, static_cast<std::size_t>(length));
    pos_ += static_cast<std::size_t>(length);
    return part;
  }

  std::string string(std::string_view field) {
    const std::uint32_t length = u32(field);
    const auto part = take(length, field);
    return {reinterpret_cast<const char*>(part.data()), part.size()};
  }

  ByteBuffer u32_bytes(std::string_view field) {
    const std::uint32_t length = u32(field);
    const auto part = take(length, field);
    return {part.begin(), part.end()};
  }

  KeyValueMap string_map(std::string_view field) {
    const std::uint32_t length = u32(field);
    const std::uint64_t at = offset();
    Cursor inner(take(length, field), at, context_, record_);
    KeyValueMap map;
    while (inner.remaining() > 0) {
      std::string key = inner.string(field);
      std::string value = inner.string(field);
      map.insert_or_assign(std::move(key), std::move(value));
    }
    return map;
  }

  std::map<std::uint16_t, std::uint64_t> id_offset_map(std::string_view field) {
    const std::uint32_t length = u32(field);
    if (length % 10 != 0) {
      fail(context_, offset() - 4,
           fmt::format("{} record: field '{}' has byte length {}, not a multiple of 10", record_, field, length));
    }
    const std::uint64_t at = offset();
    Cursor inner(take(length, field), at, context_, record_);
    std::map<std::uint16_t, std::uint64_t> map;
    while (inner.remaining() > 0) {
      const std::uint16_t id = inner.u16(field);
      map.insert_or_assign(id, inner.u64(field));
    }
    return map;
  }

  std::span<const std::byte> rest() {
    auto part = bytes_.subspan(pos_);
    pos_ = bytes_.size();
    return part;
  }

  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] std::uint64_t remaining() const { return bytes_.size() - pos_; }
  [[nodiscard]] std::uint64_t offset() const { return base_ + pos_; }

 private:
  void need(std::uint64_t length, std::string_view field) const {
    if (length > remaining()) {
      fail(context_, offset(),
           fmt::format("{} record: field '{}' needs {} bytes but only {} remain in the record", record_,
                       field, length, remaining()));
    }
  }
  std::uint64_t fixed(int width, std::string_view field) {
    const auto part = take(static_cast<std::uint64_t>(width), field);
    return load_le(part);
  }

  std::span<const std::byte> bytes_;
  std::size_t pos_ = 0;
  std::uint64_t base_;
  const ParseContext& context_;
  std::string_view record_;
};

}  // namespace

Record parse_record(std::uint8_t opcode, std::span<const std::byte> content, std::uint64_t content_offset,
                    const ParseContext& context, bool validate_crcs) {
  const std::string name = opcode_name(opcode);
  Cursor in(content, content_offset, context, name);
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader: {
      Header r;
      r.profile = in.string("profile");
      r.library = in.string("library");
      return r;
    }
    case Opcode::kFooter: {
      Footer r;
      r.summary_start = in.u64("summary_start");
      r.summary_offset_start = in.u64("summary_offset_start");
      r.summary_crc = in.u32("summary_crc");
      return r;
    }
    case Opcode::kSchema: {
      Schema r;
      r.id = in.u16("id");
      r.name = in.string("name");
      r.encoding = in.string("encoding");
      r.data = in.u32_bytes("data");
      return r;
    }
    case Opcode::kChannel: {
      Channel r;
      r.id = in.u16("id");
      r.schema_id = in.u16("schema_id");
      r.topic = in.string("topic");
      r.message_encoding = in.string("message_encoding");
      r.metadata = in.string_map("metadata");
      return r;
    }
    case Opcode::kMessage: {
      Message r;
      r.channel_id = in.u16("channel_id");
      r.sequence = in.u32("sequence");
      r.log_time = in.u64("log_time");
      r.publish_time = in.u64("publish_time");
      const auto data = in.rest();
      r.data.assign(data.begin(), data.end());
      return r;
    }
    case Opcode::kChunk: {
      Chunk r;
      r.message_start_time = in.u64("message_start_time");
      r.message_end_time = in.u64("message_end_time");
      r.uncompressed_size = in.u64("uncompressed_size");
      r.uncompressed_crc = in.u32("uncompressed_crc");
      r.compression = in.string("compression");
      r.compressed_size = in.u64("records length");
      const auto records = in.take(r.compressed_size, "records");
      r.records.assign(records.begin(), records.end());
      return r;
    }
    case Opcode::kMessageIndex: {
      MessageIndex r;
      r.channel_id = in.u16("channel_id");
      const std::uint32_t length = in.u32("records length");
      if (length % 16 != 0) {
        fail(context, in.offset() - 4,
             fmt::format("MessageIndex record: records byte length {} is not a multiple of 16", length));
      }
      const auto entries = in.take(length, "records");
      r.records.reserve(entries.size() / 16);
      for (std::size_t i = 0; i < entries.size(); i += 16) {
        r.records.push_back({load_le(entries.subspan(i, 8)), load_le(entries.subspan(i + 8, 8))});
      }
      return r;
    }
    case Opcode::kChunkIndex: {
      ChunkIndex r;
      r.message_start_time = in.u64("message_start_time");
      r.message_end_time = in.u64("message_end_time");
      r.chunk_start_offset = in.u64("chunk_start_offset");
      r.chunk_length = in.u64("chunk_length");
      r.message_index_offsets = in.id_offset_map("message_index_offsets");
      r.message_index_length = in.u64("message_index_length");
      r.compression = in.string("compression");
      r.compressed_size = in.u64("compressed_size");
      r.uncompressed_size = in.u64("uncompressed_size");
      return r;
    }
    case Opcode::kAttachment: {
      Attachment r;
      r.log_time = in.u64("log_time");
      r.create_time = in.u64("create_time");
      r.name = in.string("name");
      r.media_type = in.string("media_type");
      const std::uint64_t length = in.u64("data length");
      const auto data = in.take(length, "data");
      r.data.assign(data.begin(), data.end());
      const std::size_t crc_covers = in.position();
      const std::uint64_t crc_offset = in.offset();
      r.crc = in.u32("crc");
      if (validate_crcs && r.crc != 0) {
        const std::uint32_t actual = crc32(content.first(crc_covers));
        if (actual != r.crc) {
          fail(context, crc_offset,
               fmt::format("Attachment '{}': CRC mismatch (file says 0x{:08X}, data has 0x{:08X})", r.name,
                           r.crc, actual));
        }
      }
      return r;
    }
    case Opcode::kAttachmentIndex: {
      AttachmentIndex r;
      r.offset = in.u64("offset");
      r.length = in.u64("length");
      r.log_time = in.u64("log_time");
      r.create_time = in.u64("create_time");
      r.data_size = in.u64("data_size");
      r.name = in.string("name");
      r.media_type = in.string("media_type");
      return r;
    }
    case Opcode::kStatistics: {
      Statistics r;
      r.message_count = in.u64("message_count");
      r.schema_count = in.u16("schema_count");
      r.channel_count = in.u32("channel_count");
      r.attachment_count = in.u32("attachment_count");
      r.metadata_count = in.u32("metadata_count");
      r.chunk_count = in.u32("chunk_count");
      r.message_start_time = in.u64("message_start_time");
      r.message_end_time = in.u64("message_end_time");
      r.channel_message_counts = in.id_offset_map("channel_message_counts");
      return r;
    }
    case Opcode::kMetadata: {
      Metadata r;
      r.name = in.string("name");
      r.metadata = in.string_map("metadata");
      return r;
    }
    case Opcode::kMetadataIndex: {
      MetadataIndex r;
      r.offset = in.u64("offset");
      r.length = in.u64("length");
      r.name = in.string("name");
      return r;
    }
    case Opcode::kSummaryOffset: {
      SummaryOffset r;
      r.group_opcode = in.u8("group_opcode");
      r.group_start = in.u64("group_start");
      r.group_length = in.u64("group_length");
      return r;
    }
    case Opcode::kDataEnd: {
      DataEnd r;
      r.data_section_crc = in.u32("data_section_crc");
      return r;
    }
  }
  return UnknownRecord{opcode, content.size()};
}

// ---- Byte sources --------------------------------------------------------------------------------

namespace {

class FileSource final : public ByteSource {
 public:
  FileSource(UniqueFile file, std::uint64_t size, std::string name)
      : file_(std::move(file)), size_(size), name_(std::move(name)) {}

  [[nodiscard]] std::uint64_t size() const override { return size_; }
  [[nodiscard]] const std::string& name() const override { return name_; }

  void read(std::uint64_t offset, std::span<std::byte> out) override {
    if (out.empty()) return;
    if (offset > static_cast<std::uint64_t>(std::numeric_limits<off_t>::max()) ||
        ::fseeko(file_.get(), static_cast<off_t>(offset), SEEK_SET) != 0 ||
        std::fread(out.data(), 1, out.size(), file_.get()) != out.size()) {
      throw InputError(fmt::format("could not read {} bytes at byte offset {} (was the file truncated while "
                                   "being read?)",
                                   out.size(), offset),
                       SourceLocation{name_, 0, 0});
    }
  }

 private:
  UniqueFile file_;
  std::uint64_t size_;
  std::string name_;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(std::span<const std::byte> bytes, std::string name) : bytes_(bytes), name_(std::move(name)) {}

  [[nodiscard]] std::uint64_t size() const override { return bytes_.size(); }
  [[nodiscard]] const std::string& name() const override { return name_; }
  void read(std::uint64_t offset, std::span<std::byte> out) override {
    if (out.empty()) return;
    std::memcpy(out.data(), bytes_.data() + offset, out.size());
  }

 private:
  std::span<const std::byte> bytes_;
  std::string name_;
};

}  // namespace

std::unique_ptr<ByteSource> open_file_source(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code error;
  const auto status = std::filesystem::status(path, error);
  if (error || !std::filesystem::exists(status)) {
    throw InputError("MCAP file does not exist", SourceLocation{name, 0, 0});
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw InputError("not a regular file", SourceLocation{name, 0, 0});
  }
  UniqueFile file(std::fopen(name.c_str(), "rb"));
  if (!file) throw InputError("cannot open MCAP file for reading", SourceLocation{name, 0, 0});
  if (::fseeko(file.get(), 0, SEEK_END) != 0) {
    throw InputError("cannot determine the file size", SourceLocation{name, 0, 0});
  }
  const off_t size = ::ftello(file.get());
  if (size < 0) throw InputError("cannot determine the file size", SourceLocation{name, 0, 0});
  return std::make_unique<FileSource>(std::move(file), static_cast<std::uint64_t>(size), name);
}

std::unique_ptr<ByteSource> memory_source(std::span<const std::byte> bytes, std::string name) {
  return std::make_unique<MemorySource>(bytes, std::move(name));
}

ByteBuffer read_range(ByteSource& source, std::uint64_t offset, std::uint64_t length, std::uint64_t max_bytes,
                      const ParseContext& context, std::string_view what) {
  const std::uint64_t size = source.size();
  if (offset > size || length > size - offset) {
    fail(context, offset,
         fmt::format("{} of {} bytes extends past the end of the file ({} bytes)", what, length, size),
         "the file may be truncated; vtb::mcap::recover() salvages every complete chunk");
  }
  if (length > max_bytes) {
    fail(context, offset,
         fmt::format("{} of {} bytes exceeds the reader's limit of {} bytes (ReaderOptions::max_record_bytes)",
                     what, length, max_bytes));
  }
  ByteBuffer buffer(static_cast<std::size_t>(length));
  source.read(offset, buffer);
  return buffer;
}

}  // namespace vtb::mcap::detail
