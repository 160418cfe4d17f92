#include "serialize.hpp"

#include <cassert>
#include <string>
#include <vector>

#include "crc32.hpp"
#include "layout.hpp"
#include "record_fields.hpp"

namespace vtb::mcap::detail {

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

void ByteWriter::end_record(std::size_t mark, std::uint64_t bytes_to_follow) {
  const std::uint64_t length = out_.size() - mark - kRecordPrefixLength + bytes_to_follow;
  for (int i = 0; i < 8; ++i) out_[mark + 1 + static_cast<std::size_t>(i)] = static_cast<std::byte>((length >> (8 * i)) & 0xFFU);
}

namespace {

/// The serializing visitor of record_fields.hpp (field names are for the parser's errors only).
class FieldWriter {
 public:
  /// `content_start`: where the record's content starts in `out` (what a CRC field covers).
  FieldWriter(ByteBuffer& out, std::size_t content_start) : out_(out), w_(out), content_start_(content_start) {}

  void field(std::string_view /*name*/, std::uint8_t value) { w_.u8(value); }
  void field(std::string_view /*name*/, std::uint16_t value) { w_.u16(value); }
  void field(std::string_view /*name*/, std::uint32_t value) { w_.u32(value); }
  void field(std::string_view /*name*/, std::uint64_t value) { w_.u64(value); }
  void field(std::string_view /*name*/, const std::string& value) { w_.string(value); }
  void field(std::string_view /*name*/, const KeyValueMap& map) { w_.string_map(map); }
  void field(std::string_view /*name*/, const std::map<std::uint16_t, std::uint64_t>& map) { w_.id_offset_map(map); }

  /// The length was written by the field before; `data` may be empty when the caller writes the
  /// bytes itself (append_chunk_prefix).
  void bytes(std::string_view /*name*/, [[maybe_unused]] std::uint64_t length, std::span<const std::byte> data) {
    assert(data.empty() || data.size() == length);
    w_.bytes(data);
  }

  void entries(std::string_view /*name*/, std::uint64_t /*length*/, const std::vector<MessageIndexEntry>& entries) {
    for (const auto& entry : entries) {
      w_.u64(entry.log_time);
      w_.u64(entry.offset);
    }
  }

  void rest(std::string_view /*name*/, std::span<const std::byte> data) { w_.bytes(data); }

  /// Writes the CRC of the content so far (the record's value is not used: the writer fills it).
  void crc(std::string_view /*name*/, std::uint32_t /*value*/, std::string_view /*label*/) {
    crc_ = crc32(std::span<const std::byte>(out_.data() + content_start_, out_.size() - content_start_));
    w_.u32(crc_);
  }

  /// The CRC that crc() wrote (0 if none).
  [[nodiscard]] std::uint32_t written_crc() const { return crc_; }

 private:
  ByteBuffer& out_;
  ByteWriter w_;
  std::size_t content_start_;
  std::uint32_t crc_ = 0;
};

/// Appends a whole record; `bytes_to_follow` are content bytes the caller writes after it.
/// Returns the CRC the record carries (0 if it has none).
template <class R>
std::uint32_t append(ByteBuffer& out, Opcode opcode, const R& record, std::uint64_t bytes_to_follow = 0) {
  ByteWriter w(out);
  const auto mark = w.begin_record(opcode);
  FieldWriter writer(out, mark + kRecordPrefixLength);
  fields(writer, record);
  w.end_record(mark, bytes_to_follow);
  return writer.written_crc();
}

}  // namespace

void append_record(ByteBuffer& out, const Header& record) { append(out, Opcode::kHeader, record); }
void append_record(ByteBuffer& out, const Footer& record) { append(out, Opcode::kFooter, record); }
void append_record(ByteBuffer& out, const Schema& record) { append(out, Opcode::kSchema, record); }
void append_record(ByteBuffer& out, const Channel& record) { append(out, Opcode::kChannel, record); }
void append_record(ByteBuffer& out, const MessageIndex& record) { append(out, Opcode::kMessageIndex, record); }
void append_record(ByteBuffer& out, const ChunkIndex& record) { append(out, Opcode::kChunkIndex, record); }
void append_record(ByteBuffer& out, const AttachmentIndex& record) { append(out, Opcode::kAttachmentIndex, record); }
void append_record(ByteBuffer& out, const Statistics& record) { append(out, Opcode::kStatistics, record); }
void append_record(ByteBuffer& out, const Metadata& record) { append(out, Opcode::kMetadata, record); }
void append_record(ByteBuffer& out, const MetadataIndex& record) { append(out, Opcode::kMetadataIndex, record); }
void append_record(ByteBuffer& out, const SummaryOffset& record) { append(out, Opcode::kSummaryOffset, record); }
void append_record(ByteBuffer& out, const DataEnd& record) { append(out, Opcode::kDataEnd, record); }

void append_message(ByteBuffer& out, ChannelId channel_id, std::uint32_t sequence, Timestamp log_time,
                    Timestamp publish_time, std::span<const std::byte> data) {
  append(out, Opcode::kMessage, MessageView{channel_id, sequence, log_time, publish_time, data});
}

void append_chunk_prefix(ByteBuffer& out, const Chunk& header) {
  assert(header.records.empty());
  append(out, Opcode::kChunk, header, header.compressed_size);
}

void append_chunk(ByteBuffer& out, const Chunk& header, std::span<const std::byte> compressed_records) {
  Chunk prefix = header;
  prefix.compressed_size = compressed_records.size();
  prefix.records.clear();
  append_chunk_prefix(out, prefix);
  out.insert(out.end(), compressed_records.begin(), compressed_records.end());
}

std::uint32_t append_attachment(ByteBuffer& out, const Attachment& record) {
  return append(out, Opcode::kAttachment, record);
}

}  // namespace vtb::mcap::detail
