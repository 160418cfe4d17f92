#pragma once
// MCAP record types (https://mcap.dev/spec, major version 0), as plain value structs.
//
// The writer and both readers share these types. Every struct owns its data; a record read from a
// file stays valid after the reader that produced it is gone. Field names and orders follow the
// specification; times are uint64 nanoseconds since an epoch the recorder chooses (vtb: sim time).

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace vtb::mcap {

using SchemaId = std::uint16_t;   ///< 0 means "no schema".
using ChannelId = std::uint16_t;
using Timestamp = std::uint64_t;  ///< Nanoseconds.
using KeyValueMap = std::map<std::string, std::string>;
using ByteBuffer = std::vector<std::byte>;

/// The 8 bytes at the start and the end of every MCAP file: 0x89 "MCAP" '0' "\r\n".
inline constexpr std::array<std::byte, 8> kMagic = {
    std::byte{0x89}, std::byte{'M'}, std::byte{'C'}, std::byte{'A'},
    std::byte{'P'},  std::byte{'0'}, std::byte{'\r'}, std::byte{'\n'}};

/// Record opcodes. 0x10-0x7F are reserved for future MCAP versions, 0x80-0xFF for extensions;
/// readers skip records with opcodes they do not know.
enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Chunk", "MessageIndex", ... or "Unknown(0x42)".
[[nodiscard]] std::string opcode_name(std::uint8_t opcode);

/// Compression of chunk records. The names in the file are "", "zstd" and "lz4" (LZ4 frame format).
enum class Compression { kNone, kZstd, kLz4 };

/// "" / "zstd" / "lz4".
[[nodiscard]] std::string_view compression_name(Compression compression);

struct Header {
  std::string profile;  ///< "" or a well-known profile ("ros2", ...) or "x-..." for custom ones.
  std::string library;  ///< Writer name and version, e.g. "vtb 0.1.0".
};

struct Footer {
  std::uint64_t summary_start = 0;         ///< File offset of the summary section; 0 = none.
  std::uint64_t summary_offset_start = 0;  ///< File offset of the summary offset section; 0 = none.
  std::uint32_t summary_crc = 0;           ///< CRC32 of summary start .. footer prefix; 0 = none.
};

struct Schema {
  SchemaId id = 0;
  std::string name;      ///< e.g. "vtb.LaserScan".
  std::string encoding;  ///< e.g. "jsonschema"; "" = no schema data.
  ByteBuffer data;

  friend bool operator==(const Schema&, const Schema&) = default;
};

struct Channel {
  ChannelId id = 0;
  SchemaId schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< e.g. "json".
  KeyValueMap metadata;

  friend bool operator==(const Channel&, const Channel&) = default;
};

struct Message {
  ChannelId channel_id = 0;
  std::uint32_t sequence = 0;
  Timestamp log_time = 0;
  Timestamp publish_time = 0;
  ByteBuffer data;

  /// The payload as text (for JSON payloads).
  [[nodiscard]] std::string_view data_as_string() const {
    return {reinterpret_cast<const char*>(data.data()), data.size()};
  }
};

/// A Chunk record. `records` holds the (possibly compressed) inner records; readers that hand a
/// Chunk to their caller leave it empty after expanding it.
struct Chunk {
  Timestamp message_start_time = 0;
  Timestamp message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;  ///< 0 = not available.
  std::string compression;
  std::uint64_t compressed_size = 0;   ///< Size of the records field in the file.
  ByteBuffer records;
};

struct MessageIndexEntry {
  Timestamp log_time = 0;
  std::uint64_t offset = 0;  ///< Offset of the message record in the uncompressed chunk data.

  friend bool operator==(const MessageIndexEntry&, const MessageIndexEntry&) = default;
};

struct MessageIndex {
  ChannelId channel_id = 0;
  std::vector<MessageIndexEntry> records;
};

struct ChunkIndex {
  Timestamp message_start_time = 0;
  Timestamp message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  ///< Whole record: opcode + length + content.
  std::map<ChannelId, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Attachment {
  Timestamp log_time = 0;
  Timestamp create_time = 0;
  std::string name;
  std::string media_type;  ///< MIME type, e.g. "text/plain".
  ByteBuffer data;
  std::uint32_t crc = 0;   ///< Filled by the writer; checked by readers when non-zero.
};

struct AttachmentIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  Timestamp log_time = 0;
  Timestamp create_time = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  Timestamp message_start_time = 0;
  Timestamp message_end_time = 0;
  std::map<ChannelId, std::uint64_t> channel_message_counts;
};

struct Metadata {
  std::string name;
  KeyValueMap metadata;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

struct DataEnd {
  std::uint32_t data_section_crc = 0;
};

/// A record whose opcode this library does not know; its content is skipped.
struct UnknownRecord {
  std::uint8_t opcode = 0;
  std::uint64_t content_length = 0;
};

using Record = std::variant<Header, Footer, Schema, Channel, Message, Chunk, MessageIndex, ChunkIndex,
                            Attachment, AttachmentIndex, Statistics, Metadata, MetadataIndex,
                            SummaryOffset, DataEnd, UnknownRecord>;

}  // namespace vtb::mcap
