#include "parse.hpp"

#include <utility>

#include <fmt/format.h>

#include "crc32.hpp"
#include "record_fields.hpp"
#include "vtb/core/error.hpp"

namespace vtb::mcap::detail {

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

std::uint64_t load_le(std::span<const std::byte> bytes) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < bytes.size() && i < 8; ++i) {
    value |= static_cast<std::uint64_t>(std::to_integer<std::uint8_t>(bytes[i])) << (8 * i);
  }
  return value;
}

namespace {

/// The parsing visitor of record_fields.hpp: bounds-checked reading of one record's content.
/// Every length is checked against the bytes that remain before anything is allocated.
class FieldReader {
 public:
  FieldReader(std::span<const std::byte> bytes, std::uint64_t base_offset, const ParseContext& context,
              std::string_view record, bool validate_crcs)
      : bytes_(bytes), base_(base_offset), context_(context), record_(record), validate_crcs_(validate_crcs) {}

  void field(std::string_view name, std::uint8_t& value) { value = static_cast<std::uint8_t>(fixed(1, name)); }
  void field(std::string_view name, std::uint16_t& value) { value = static_cast<std::uint16_t>(fixed(2, name)); }
  void field(std::string_view name, std::uint32_t& value) { value = static_cast<std::uint32_t>(fixed(4, name)); }
  void field(std::string_view name, std::uint64_t& value) { value = fixed(8, name); }

  void field(std::string_view name, std::string& value) {
    std::uint32_t length = 0;
    field(name, length);
    const auto part = take(length, name);
    value.assign(reinterpret_cast<const char*>(part.data()), part.size());
  }

  void field(std::string_view name, KeyValueMap& map) {
    FieldReader inner = nested(name);
    while (inner.remaining() > 0) {
      std::string key;
      std::string value;
      inner.field(name, key);
      inner.field(name, value);
      map.insert_or_assign(std::move(key), std::move(value));
    }
  }

  void field(std::string_view name, std::map<std::uint16_t, std::uint64_t>& map) {
    FieldReader inner = nested(name, 10);
    while (inner.remaining() > 0) {
      std::uint16_t id = 0;
      std::uint64_t value = 0;
      inner.field(name, id);
      inner.field(name, value);
      map.insert_or_assign(id, value);
    }
  }

  void bytes(std::string_view name, std::uint64_t length, ByteBuffer& data) {
    const auto part = take(length, name);
    data.assign(part.begin(), part.end());
  }

  void entries(std::string_view name, std::uint64_t length, std::vector<MessageIndexEntry>& out) {
    if (length % 16 != 0) {
      fail(context_, offset() - 4,
           fmt::format("{} record: {} byte length {} is not a multiple of 16", record_, name, length));
    }
    const auto part = take(length, name);
    out.reserve(part.size() / 16);
    for (std::size_t i = 0; i < part.size(); i += 16) {
      out.push_back({load_le(part.subspan(i, 8)), load_le(part.subspan(i + 8, 8))});
    }
  }

  void rest(std::string_view /*name*/, ByteBuffer& data) {
    const auto part = bytes_.subspan(pos_);
    pos_ = bytes_.size();
    data.assign(part.begin(), part.end());
  }

  void crc(std::string_view name, std::uint32_t& value, std::string_view label) {
    const std::size_t covered = pos_;
    const std::uint64_t at = offset();
    field(name, value);
    if (validate_crcs_ && value != 0) {
      const std::uint32_t actual = crc32(bytes_.first(covered));
      if (actual != value) {
        fail(context_, at,
             fmt::format("{} '{}': CRC mismatch (file says 0x{:08X}, data has 0x{:08X})", record_, label, value,
                         actual));
      }
    }
  }

 private:
  [[nodiscard]] std::uint64_t remaining() const { return bytes_.size() - pos_; }
  [[nodiscard]] std::uint64_t offset() const { return base_ + pos_; }

  std::span<const std::byte> take(std::uint64_t length, std::string_view name) {
    if (length > remaining()) {
      fail(context_, offset(),
           fmt::format("{} record: field '{}' needs {} bytes but only {} remain in the record", record_, name,
                       length, remaining()));
    }
    auto part = bytes_.subspan(pos_, static_cast<std::size_t>(length));
    pos_ += static_cast<std::size_t>(length);
    return part;
  }

  std::uint64_t fixed(int width, std::string_view name) { return load_le(take(static_cast<std::uint64_t>(width), name)); }

  /// A reader over the next field: a uint32 byte length (a multiple of `multiple_of`) and the
  /// bytes it counts, which the returned reader reads.
  FieldReader nested(std::string_view name, std::uint32_t multiple_of = 1) {
    std::uint32_t length = 0;
    field(name, length);
    if (length % multiple_of != 0) {
      fail(context_, offset() - 4,
           fmt::format("{} record: field '{}' has byte length {}, not a multiple of {}", record_, name, length,
                       multiple_of));
    }
    const std::uint64_t at = offset();
    return FieldReader(take(length, name), at, context_, record_, validate_crcs_);
  }

  std::span<const std::byte> bytes_;
  std::size_t pos_ = 0;
  std::uint64_t base_;
  const ParseContext& context_;
  std::string_view record_;
  bool validate_crcs_;
};

template <class R>
R read(FieldReader& in) {
  R record;
  fields(in, record);
  return record;
}

}  // namespace

Record parse_record(std::uint8_t opcode, std::span<const std::byte> content, std::uint64_t content_offset,
                    const ParseContext& context, bool validate_crcs) {
  const std::string name = opcode_name(opcode);
  FieldReader in(content, content_offset, context, name, validate_crcs);
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader: return read<Header>(in);
    case Opcode::kFooter: return read<Footer>(in);
    case Opcode::kSchema: return read<Schema>(in);
    case Opcode::kChannel: return read<Channel>(in);
    case Opcode::kMessage: return read<Message>(in);
    case Opcode::kChunk: return read<Chunk>(in);
    case Opcode::kMessageIndex: return read<MessageIndex>(in);
    case Opcode::kChunkIndex: return read<ChunkIndex>(in);
    case Opcode::kAttachment: return read<Attachment>(in);
    case Opcode::kAttachmentIndex: return read<AttachmentIndex>(in);
    case Opcode::kStatistics: return read<Statistics>(in);
    case Opcode::kMetadata: return read<Metadata>(in);
    case Opcode::kMetadataIndex: return read<MetadataIndex>(in);
    case Opcode::kSummaryOffset: return read<SummaryOffset>(in);
    case Opcode::kDataEnd: return read<DataEnd>(in);
  }
  return UnknownRecord{opcode, content.size()};
}

}  // namespace vtb::mcap::detail
