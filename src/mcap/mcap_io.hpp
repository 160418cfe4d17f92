#pragma once
// Internal: little-endian serialization and bounds-checked parsing of MCAP records, CRC32, and the
// byte sources the readers read from. Not installed; include only from src/mcap/*.cpp (and its white-box tests).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "vtb/mcap/records.hpp"

namespace vtb::mcap::detail {

/// Length of the opcode + content-length prefix of every record.
inline constexpr std::uint64_t kRecordPrefixLength = 9;
/// Length of a whole Footer record (prefix + 8 + 8 + 4).
inline constexpr std::uint64_t kFooterRecordLength = kRecordPrefixLength + 20;
/// Length of a whole DataEnd record (prefix + 4).
inline constexpr std::uint64_t kDataEndRecordLength = kRecordPrefixLength + 4;

// ---- CRC32 (IEEE 802.3 polynomial, as zlib computes it) ----------------------------------------

[[nodiscard]] std::uint32_t crc32_update(std::uint32_t crc, std::span<const std::byte> bytes);
[[nodiscard]] inline std::uint32_t crc32(std::span<const std::byte> bytes) { return crc32_update(0, bytes); }

// ---- Errors --------------------------------------------------------------------------------------

/// Where parsing happens, so that errors can name the file and the byte offset.
struct ParseContext {
  std::string_view file;                    ///< Path (or a name for in-memory data).
  std::optional<std::uint64_t> chunk_offset; ///< Set while parsing decompressed chunk records.
};

/// Throws vtb::InputError: "<file>: error: corrupt MCAP data: <what> (at byte offset N[ ...])".
[[noreturn]] void fail(const ParseContext& context, std::uint64_t offset, std::string_view what,
                       std::string suggestion = {});

// ---- Serialization -------------------------------------------------------------------------------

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
  /// Patches the content length of the record started at `mark`.
  void end_record(std::size_t mark);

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
/// A Chunk record around already-compressed records.
void append_chunk(ByteBuffer& out, const Chunk& header, std::span<const std::byte> compressed_records);
/// The part of a Chunk record before its `compressed_size` record bytes (which the caller writes
/// next, without copying them into `out`).
void append_chunk_prefix(ByteBuffer& out, const Chunk& header, std::uint64_t compressed_size);
/// An Attachment record; its CRC is computed here (over all preceding fields of the content).
/// Returns the CRC.
std::uint32_t append_attachment(ByteBuffer& out, const Attachment& record);

// ---- Parsing -------------------------------------------------------------------------------------

/// Parses one record's content. `content_offset` is where the content starts (for errors).
/// Unknown opcodes become UnknownRecord. A Chunk keeps its compressed `records`.
/// `validate_crcs` controls the attachment CRC check (chunk CRCs are checked when expanding).
[[nodiscard]] Record parse_record(std::uint8_t opcode, std::span<const std::byte> content,
                                  std::uint64_t content_offset, const ParseContext& context,
                                  bool validate_crcs);

/// Reads a little-endian integer from exactly `N` bytes.
[[nodiscard]] std::uint64_t load_le(std::span<const std::byte> bytes);

// ---- Byte sources --------------------------------------------------------------------------------

/// Random-access bytes the readers read from: a file or a memory buffer.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  [[nodiscard]] virtual std::uint64_t size() const = 0;
  /// Fills `out` from `offset`; the caller has checked offset + out.size() <= size().
  virtual void read(std::uint64_t offset, std::span<std::byte> out) = 0;
  [[nodiscard]] virtual const std::string& name() const = 0;
};

/// Opens a file for reading; throws vtb::InputError if it does not exist or cannot be read.
[[nodiscard]] std::unique_ptr<ByteSource> open_file_source(const std::filesystem::path& path);
/// Reads from caller-owned memory, which must outlive the source.
[[nodiscard]] std::unique_ptr<ByteSource> memory_source(std::span<const std::byte> bytes, std::string name);

/// Reads `length` bytes at `offset` into a new buffer after checking the range against the source
/// size and `max_bytes` (so a hostile length never causes a large allocation).
[[nodiscard]] ByteBuffer read_range(ByteSource& source, std::uint64_t offset, std::uint64_t length,
                                    std::uint64_t max_bytes, const ParseContext& context,
                                    std::string_view what);

// ---- Files ---------------------------------------------------------------------------------------

/// std::FILE* owned by a unique_ptr.
struct FileCloser {
  void operator()(std::FILE* file) const noexcept { std::fclose(file); }
};
using UniqueFile = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace vtb::mcap::detail
