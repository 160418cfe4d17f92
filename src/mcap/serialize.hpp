#pragma once
// Internal: little-endian serialization of MCAP records (their fields: record_fields.hpp).

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string_view>

#include "vtb/mcap/records.hpp"

namespace vtb::mcap::detail {

/// Appends little-endian fields to a growing buffer.
class ByteWriter {
 public:
  explicit ByteWriter(ByteBuffer& out) : out_(out) {}

  void u8(std::uint8_t value) { out_.push_back(std::byte{value}); }
  void u16(std::uint16_t value) { fixed(value, 2); }
  void u32(std::uint32_t value) { fixed(value, 4); }
  void u64(std::uint64_t value) { fixed(value, 8); }
  void bytes(std::span<const std::byte> data) { out_.insert(out_.end(), data.begin(), data.end()); }
  void string(std::string_view text);              ///< uint32 length + bytes.
  void string_map(const KeyValueMap& map);         ///< uint32 byte length + (string, string)...
  void id_offset_map(const std::map<std::uint16_t, std::uint64_t>& map);  ///< uint32 + (u16, u64)...

  /// Starts a record: writes the opcode and a length placeholder; returns a mark for end_record.
  [[nodiscard]] std::size_t begin_record(Opcode opcode);
  /// Patches the content length of the record started at `mark`: the bytes written since, plus
  /// `bytes_to_follow` that the caller writes elsewhere.
  void end_record(std::size_t mark, std::uint64_t bytes_to_follow = 0);

  [[nodiscard]] std::size_t size() const { return out_.size(); }

 private:
  void fixed(std::uint64_t value, int width);
  ByteBuffer& out_;
};

void append_record(ByteBuffer& out, const Header& record);
void append_record(ByteBuffer& out, const Footer& record);
void append_record(ByteBuffer& out, const Schema& record);
void append_record(ByteBuffer& out, const Channel& record);
void append_record(ByteBuffer& out, const MessageIndex& record);
void append_record(ByteBuffer& out, const ChunkIndex& record);
void append_record(ByteBuffer& out, const AttachmentIndex& record);
void append_record(ByteBuffer& out, const Statistics& record);
void append_record(ByteBuffer& out, const Metadata& record);
void append_record(ByteBuffer& out, const MetadataIndex& record);
void append_record(ByteBuffer& out, const SummaryOffset& record);
void append_record(ByteBuffer& out, const DataEnd& record);
/// A Message record, without copying the payload into a Message first.
void append_message(ByteBuffer& out, ChannelId channel_id, std::uint32_t sequence, Timestamp log_time,
                    Timestamp publish_time, std::span<const std::byte> data);
/// A Chunk record around already-compressed records (`header.records` and
/// `header.compressed_size` are not used).
void append_chunk(ByteBuffer& out, const Chunk& header, std::span<const std::byte> compressed_records);
/// The part of a Chunk record before its records: the caller writes `header.compressed_size`
/// bytes of records next, without copying them into `out`. `header.records` must be empty.
void append_chunk_prefix(ByteBuffer& out, const Chunk& header);
/// An Attachment record; its CRC is computed here (over all preceding fields of the content).
/// Returns the CRC.
std::uint32_t append_attachment(ByteBuffer& out, const Attachment& record);

}  // namespace vtb::mcap::detail
