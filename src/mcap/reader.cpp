#include "vtb/mcap/reader.hpp"

#include <algorithm>
#include <deque>
#include <utility>

#include <fmt/format.h>

#include "compression.hpp"
#include "mcap_io.hpp"
#include "vtb/core/error.hpp"

namespace vtb::mcap {

using detail::fail;
using detail::kRecordPrefixLength;
using detail::load_le;
using detail::ParseContext;

void ReaderOptions::validate() const {
  if (max_record_bytes < 1024) {
    throw InputError(fmt::format("ReaderOptions::max_record_bytes is {}; it must be at least 1024", max_record_bytes));
  }
}

namespace {

constexpr const char* kRecoverHint = "the file may be truncated; vtb::mcap::recover() salvages every complete chunk";

/// A Schema, Channel or Message record from inside a chunk, with its offset in the chunk's
/// uncompressed records.
struct ChunkRecord {
  std::uint64_t offset_in_chunk = 0;
  Record record;
};

/// Decompresses a chunk, checks its CRC and parses the records inside. Unknown opcodes are skipped;
/// records that do not belong in a chunk are errors.
std::vector<ChunkRecord> expand_chunk(const Chunk& chunk, std::uint64_t chunk_offset, const ReaderOptions& options,
                                      std::string_view file) {
  const ParseContext file_context{file, std::nullopt};
  const ByteBuffer data = detail::decompress(chunk.compression, chunk.records, chunk.uncompressed_size,
                                             options.max_record_bytes, file_context, chunk_offset);
  if (options.validate_crcs && chunk.uncompressed_crc != 0) {
    const std::uint32_t actual = detail::crc32(data);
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
        records.push_back({pos, detail::parse_record(opcode, content, pos + kRecordPrefixLength, context,
                                                     options.validate_crcs)});
        break;
      default:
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

bool overlaps(Timestamp start, Timestamp end, const MessageFilter& filter) {
  return start <= filter.end_time && end >= filter.start_time;
}

}  // namespace

// =================================================================================================
// IndexedReader
// =================================================================================================

struct IndexedReader::Impl {
  std::unique_ptr<detail::ByteSource> source;
  ReaderOptions options;
  FileSummary summary;
  std::uint64_t header_end = 0;
  std::uint64_t data_end = 0;  ///< = summary start

  [[nodiscard]] ParseContext context() const { return {source->name(), std::nullopt}; }

  void load();
  std::vector<ChunkRecord> load_chunk(const ChunkIndex& index);
  /// Reads a whole record [offset, offset + length) that must have `opcode`; returns its content.
  ByteBuffer read_record(std::uint64_t offset, std::uint64_t length, Opcode opcode, std::string_view what);
};

void IndexedReader::Impl::load() {
  options.validate();
  const ParseContext ctx = context();
  const std::uint64_t size = source->size();
  const std::uint64_t magic_size = kMagic.size();
  if (size == 0) fail(ctx, 0, "the file is empty (0 bytes); it is not an MCAP file");
  if (size < magic_size) fail(ctx, 0, fmt::format("the file is only {} bytes long; it is not an MCAP file", size));
  ByteBuffer magic(kMagic.size());
  source->read(0, magic);
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
    fail(ctx, 0, "bad magic: this is not an MCAP file (or not MCAP version 0)");
  }
  const std::uint64_t minimum = magic_size + kRecordPrefixLength + 8 + detail::kFooterRecordLength + magic_size;
  if (size < minimum) {
    fail(ctx, size, fmt::format("the file is only {} bytes long and ends before its footer", size), kRecoverHint);
  }
  source->read(size - magic_size, magic);
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
    fail(ctx, size - magic_size, "no closing magic: the file is truncated or was not closed", kRecoverHint);
  }

  // Footer.
  const std::uint64_t footer_offset = size - magic_size - detail::kFooterRecordLength;
  ByteBuffer footer_bytes(detail::kFooterRecordLength);
  source->read(footer_offset, footer_bytes);
  if (std::to_integer<std::uint8_t>(footer_bytes[0]) != static_cast<std::uint8_t>(Opcode::kFooter) ||
      load_le(std::span<const std::byte>(footer_bytes).subspan(1, 8)) != 20) {
    fail(ctx, footer_offset, "no Footer record before the closing magic");
  }
  const auto footer = std::get<Footer>(detail::parse_record(
      static_cast<std::uint8_t>(Opcode::kFooter), std::span<const std::byte>(footer_bytes).subspan(kRecordPrefixLength),
      footer_offset + kRecordPrefixLength, ctx, options.validate_crcs));

  // Header.
  ByteBuffer prefix(kRecordPrefixLength);
  source->read(magic_size, prefix);
  if (std::to_integer<std::uint8_t>(prefix[0]) != static_cast<std::uint8_t>(Opcode::kHeader)) {
    fail(ctx, magic_size,
         fmt::format("the first record is a {}, not a Header", opcode_name(std::to_integer<std::uint8_t>(prefix[0]))));
  }
  const std::uint64_t header_length = load_le(std::span<const std::byte>(prefix).subspan(1, 8));
  if (header_length > footer_offset - magic_size - kRecordPrefixLength) {
    fail(ctx, magic_size, fmt::format("Header record of content length {} overlaps the footer", header_length));
  }
  const ByteBuffer header_content = detail::read_range(*source, magic_size + kRecordPrefixLength, header_length,
                                                       options.max_record_bytes, ctx, "Header record");
  summary.header = std::get<Header>(detail::parse_record(static_cast<std::uint8_t>(Opcode::kHeader), header_content,
                                                         magic_size + kRecordPrefixLength, ctx, options.validate_crcs));
  header_end = magic_size + kRecordPrefixLength + header_length;

  // Summary section.
  if (footer.summary_start == 0) {
    fail(ctx, footer_offset, "the file has no summary section, so it cannot be read by index",
         "read it with vtb::mcap::StreamReader, or rewrite it with vtb::mcap::recover()");
  }
  if (footer.summary_start < header_end || footer.summary_start > footer_offset) {
    fail(ctx, footer_offset,
         fmt::format("Footer: summary_start {} is outside the file's records [{}, {}]", footer.summary_start,
                     header_end, footer_offset));
  }
  if (footer.summary_offset_start != 0 &&
      (footer.summary_offset_start < footer.summary_start || footer.summary_offset_start > footer_offset)) {
    fail(ctx, footer_offset,
         fmt::format("Footer: summary_offset_start {} is outside the summary [{}, {}]", footer.summary_offset_start,
                     footer.summary_start, footer_offset));
  }
  data_end = footer.summary_start;
  const ByteBuffer summary_bytes = detail::read_range(*source, footer.summary_start, footer_offset - footer.summary_start,
                                                      options.max_record_bytes, ctx, "summary section");
  if (options.validate_crcs && footer.summary_crc != 0) {
    std::uint32_t crc = detail::crc32(summary_bytes);
    crc = detail::crc32_update(crc, std::span<const std::byte>(footer_bytes).first(detail::kFooterRecordLength - 4));
    if (crc != footer.summary_crc) {
      fail(ctx, footer_offset,
           fmt::format("summary CRC mismatch (footer says 0x{:08X}, summary has 0x{:08X})", footer.summary_crc, crc));
    }
  }
  const std::uint64_t summary_end =
      footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_offset;
  std::optional<Statistics> statistics;
  std::map<ChannelId, Channel> channels;
  std::size_t pos = 0;
  const auto records_length = static_cast<std::size_t>(summary_end - footer.summary_start);
  while (pos < records_length) {
    const std::uint64_t at = footer.summary_start + pos;
    const std::size_t left = records_length - pos;
    if (left < kRecordPrefixLength) fail(ctx, at, "incomplete record prefix at the end of the summary section");
    const auto opcode = std::to_integer<std::uint8_t>(summary_bytes[pos]);
    const std::uint64_t length = load_le(std::span<const std::byte>(summary_bytes).subspan(pos + 1, 8));
    if (length > left - kRecordPrefixLength) {
      fail(ctx, at,
           fmt::format("{} record of content length {} extends past the end of the summary section",
                       opcode_name(opcode), length));
    }
    const auto content = std::span<const std::byte>(summary_bytes)
                             .subspan(pos + kRecordPrefixLength, static_cast<std::size_t>(length));
    Record record = detail::parse_record(opcode, content, at + kRecordPrefixLength, ctx, options.validate_crcs);
    if (auto* schema = std::get_if<Schema>(&record)) {
      if (schema->id != 0) summary.schemas.try_emplace(schema->id, std::move(*schema));
    } else if (auto* channel = std::get_if<Channel>(&record)) {
      channels.try_emplace(channel->id, std::move(*channel));
    } else if (auto* stats = std::get_if<Statistics>(&record)) {
      statistics = std::move(*stats);
    } else if (auto* chunk_index = std::get_if<ChunkIndex>(&record)) {
      if (chunk_index->chunk_start_offset < header_end || chunk_index->chunk_length < kRecordPrefixLength ||
          chunk_index->chunk_start_offset > data_end || chunk_index->chunk_length > data_end - chunk_index->chunk_start_offset) {
        fail(ctx, at,
             fmt::format("ChunkIndex: chunk [{}, +{}) lies outside the data section [{}, {})",
                         chunk_index->chunk_start_offset, chunk_index->chunk_length, header_end, data_end));
      }
      summary.chunk_indexes.push_back(std::move(*chunk_index));
    } else if (auto* metadata_index = std::get_if<MetadataIndex>(&record)) {
      summary.metadata.push_back(std::move(*metadata_index));
    } else if (auto* attachment_index = std::get_if<AttachmentIndex>(&record)) {
      summary.attachments.push_back(std::move(*attachment_index));
    }
    pos += kRecordPrefixLength + static_cast<std::size_t>(length);
  }

  for (auto& [id, channel] : channels) {
    ChannelSummary entry;
    const auto schema = summary.schemas.find(channel.schema_id);
    entry.schema_name = schema != summary.schemas.end() ? schema->second.name : std::string();
    entry.channel = std::move(channel);
    summary.channels.emplace(id, std::move(entry));
  }
  for (const auto& index : summary.chunk_indexes) summary.compressions.insert(index.compression);
  summary.chunk_count = summary.chunk_indexes.size();
  summary.from_index = true;

  if (statistics) {
    summary.message_count = statistics->message_count;
    summary.message_start_time = statistics->message_start_time;
    summary.message_end_time = statistics->message_end_time;
    for (const auto& [id, count] : statistics->channel_message_counts) {
      const auto channel = summary.channels.find(id);
      if (channel != summary.channels.end()) channel->second.message_count = count;
    }
  } else {
    // No Statistics record: count by reading every chunk.
    bool any = false;
    for (const auto& index : summary.chunk_indexes) {
      for (const auto& record : load_chunk(index)) {
        const auto* message = std::get_if<Message>(&record.record);
        if (message == nullptr) continue;
        summary.message_count += 1;
        summary.message_start_time = any ? std::min(summary.message_start_time, message->log_time) : message->log_time;
        summary.message_end_time = any ? std::max(summary.message_end_time, message->log_time) : message->log_time;
        any = true;
        const auto channel = summary.channels.find(message->channel_id);
        if (channel != summary.channels.end()) channel->second.message_count += 1;
      }
    }
  }
}

ByteBuffer IndexedReader::Impl::read_record(std::uint64_t offset, std::uint64_t length, Opcode opcode,
                                            std::string_view what) {
  const ParseContext ctx = context();
  if (length < kRecordPrefixLength || offset < header_end || offset > data_end || length > data_end - offset) {
    fail(ctx, offset, fmt::format("{} [{}, +{}) lies outside the data section [{}, {})", what, offset, length,
                                  header_end, data_end));
  }
  ByteBuffer bytes = detail::read_range(*source, offset, length, options.max_record_bytes, ctx, what);
  if (std::to_integer<std::uint8_t>(bytes[0]) != static_cast<std::uint8_t>(opcode) ||
      load_le(std::span<const std::byte>(bytes).subspan(1, 8)) != length - kRecordPrefixLength) {
    fail(ctx, offset,
         fmt::format("{} points at byte offset {}, but no {} record of that length is there", what, offset,
                     opcode_name(static_cast<std::uint8_t>(opcode))));
  }
  bytes.erase(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(kRecordPrefixLength));
  return bytes;
}

std::vector<ChunkRecord> IndexedReader::Impl::load_chunk(const ChunkIndex& index) {
  const ByteBuffer content = read_record(index.chunk_start_offset, index.chunk_length, Opcode::kChunk, "ChunkIndex");
  const auto chunk = std::get<Chunk>(detail::parse_record(static_cast<std::uint8_t>(Opcode::kChunk), content,
                                                          index.chunk_start_offset + kRecordPrefixLength, context(),
                                                          options.validate_crcs));
  auto records = expand_chunk(chunk, index.chunk_start_offset, options, source->name());
  const ParseContext ctx{source->name(), index.chunk_start_offset};
  for (const auto& record : records) {
    const auto* message = std::get_if<Message>(&record.record);
    if (message != nullptr && !summary.channels.contains(message->channel_id)) {
      fail(ctx, record.offset_in_chunk,
           fmt::format("Message on channel id {}, which the summary section does not list", message->channel_id));
    }
  }
  return records;
}

IndexedReader::IndexedReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
IndexedReader::~IndexedReader() = default;
IndexedReader::IndexedReader(IndexedReader&&) noexcept = default;
IndexedReader& IndexedReader::operator=(IndexedReader&&) noexcept = default;

IndexedReader IndexedReader::open(const std::filesystem::path& path, ReaderOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->source = detail::open_file_source(path);
  impl->options = options;
  impl->load();
  return IndexedReader(std::move(impl));
}

IndexedReader IndexedReader::from_memory(std::span<const std::byte> bytes, std::string name, ReaderOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->source = detail::memory_source(bytes, std::move(name));
  impl->options = options;
  impl->load();
  return IndexedReader(std::move(impl));
}

const FileSummary& IndexedReader::summary() const { return impl_->summary; }

const Channel& IndexedReader::channel(ChannelId id) const {
  const auto found = impl_->summary.channels.find(id);
  if (found == impl_->summary.channels.end()) {
    throw InputError(fmt::format("the file has no channel with id {}", id), SourceLocation{impl_->source->name(), 0, 0});
  }
  return found->second.channel;
}

Metadata IndexedReader::read_metadata(const MetadataIndex& index) {
  const ByteBuffer content = impl_->read_record(index.offset, index.length, Opcode::kMetadata, "MetadataIndex");
  return std::get<Metadata>(detail::parse_record(static_cast<std::uint8_t>(Opcode::kMetadata), content,
                                                 index.offset + kRecordPrefixLength, impl_->context(),
                                                 impl_->options.validate_crcs));
}

Attachment IndexedReader::read_attachment(const AttachmentIndex& index) {
  const ByteBuffer content = impl_->read_record(index.offset, index.length, Opcode::kAttachment, "AttachmentIndex");
  return std::get<Attachment>(detail::parse_record(static_cast<std::uint8_t>(Opcode::kAttachment), content,
                                                   index.offset + kRecordPrefixLength, impl_->context(),
                                                   impl_->options.validate_crcs));
}

// ---- MessageCursor -------------------------------------------------------------------------------

struct MessageCursor::State {
  IndexedReader::Impl* reader = nullptr;  // non-owning; the reader outlives the cursor
  MessageFilter filter;
  bool all_channels = true;
  std::set<ChannelId> channels;
  std::vector<ChunkIndex> chunks;  // candidates, ordered by start time
  std::size_t next_chunk = 0;

  struct Pending {
    Timestamp log_time;
    std::uint64_t chunk_offset;  // file order breaks ties
    std::uint64_t offset_in_chunk;
    Message message;
  };
  std::vector<Pending> heap;  // min-heap on (log_time, chunk_offset, offset_in_chunk)

  static bool later(const Pending& a, const Pending& b) {
    if (a.log_time != b.log_time) return a.log_time > b.log_time;
    if (a.chunk_offset != b.chunk_offset) return a.chunk_offset > b.chunk_offset;
    return a.offset_in_chunk > b.offset_in_chunk;
  }

  void load_next_chunk() {
    const ChunkIndex& index = chunks[next_chunk++];
    for (auto& record : reader->load_chunk(index)) {
      auto* message = std::get_if<Message>(&record.record);
      if (message == nullptr) continue;
      if (message->log_time < filter.start_time || message->log_time > filter.end_time) continue;
      if (!all_channels && !channels.contains(message->channel_id)) continue;
      heap.push_back({message->log_time, index.chunk_start_offset, record.offset_in_chunk, std::move(*message)});
      std::push_heap(heap.begin(), heap.end(), later);
    }
  }
};

MessageCursor::MessageCursor(std::unique_ptr<State> state) : state_(std::move(state)) {}
MessageCursor::~MessageCursor() = default;
MessageCursor::MessageCursor(MessageCursor&&) noexcept = default;
MessageCursor& MessageCursor::operator=(MessageCursor&&) noexcept = default;

std::optional<Message> MessageCursor::next() {
  State& s = *state_;
  while (s.next_chunk < s.chunks.size() &&
         (s.heap.empty() || s.chunks[s.next_chunk].message_start_time <= s.heap.front().log_time)) {
    s.load_next_chunk();
  }
  if (s.heap.empty()) return std::nullopt;
  std::pop_heap(s.heap.begin(), s.heap.end(), State::later);
  Message message = std::move(s.heap.back().message);
  s.heap.pop_back();
  return message;
}

MessageCursor IndexedReader::messages(MessageFilter filter) {
  auto state = std::make_unique<MessageCursor::State>();
  state->reader = impl_.get();
  state->all_channels = filter.topics.empty();
  for (const auto& [id, entry] : impl_->summary.channels) {
    if (std::find(filter.topics.begin(), filter.topics.end(), entry.channel.topic) != filter.topics.end()) {
      state->channels.insert(id);
    }
  }
  for (const auto& index : impl_->summary.chunk_indexes) {
    if (!overlaps(index.message_start_time, index.message_end_time, filter)) continue;
    if (!state->all_channels && !index.message_index_offsets.empty() &&
        std::none_of(state->channels.begin(), state->channels.end(),
                     [&](ChannelId id) { return index.message_index_offsets.contains(id); })) {
      continue;
    }
    if (!state->all_channels && state->channels.empty()) continue;
    state->chunks.push_back(index);
  }
  std::stable_sort(state->chunks.begin(), state->chunks.end(), [](const ChunkIndex& a, const ChunkIndex& b) {
    return a.message_start_time < b.message_start_time;
  });
  state->filter = std::move(filter);
  return MessageCursor(std::move(state));
}

std::vector<Message> IndexedReader::read_messages(const MessageFilter& filter) {
  std::vector<Message> out;
  auto cursor = messages(filter);
  while (auto message = cursor.next()) out.push_back(std::move(*message));
  return out;
}

// =================================================================================================
// StreamReader
// =================================================================================================

struct StreamReader::Impl {
  std::unique_ptr<detail::ByteSource> source;
  StreamReaderOptions options;
  Header header;
  std::map<SchemaId, Schema> schemas;
  std::map<ChannelId, Channel> channels;
  StreamStatus status;
  std::uint64_t pos = 0;
  std::uint32_t data_crc = 0;
  bool in_data_section = true;
  bool done = false;
  std::deque<StreamRecord> pending;

  [[nodiscard]] ParseContext context() const { return {source->name(), std::nullopt}; }

  void start();
  std::optional<StreamRecord> next();
  /// Stops the stream (allow_truncation) or throws.
  std::optional<StreamRecord> stop(std::uint64_t at, const std::string& reason);
  void remember(const Record& record, const ParseContext& ctx, std::uint64_t at);
};

void StreamReader::Impl::start() {
  options.validate();
  const ParseContext ctx = context();
  const std::uint64_t size = source->size();
  status.file_bytes = size;
  if (size == 0) fail(ctx, 0, "the file is empty (0 bytes); it is not an MCAP file");
  if (size < kMagic.size()) fail(ctx, 0, fmt::format("the file is only {} bytes long; it is not an MCAP file", size));
  ByteBuffer magic(kMagic.size());
  source->read(0, magic);
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
    fail(ctx, 0, "bad magic: this is not an MCAP file (or not MCAP version 0)");
  }
  data_crc = detail::crc32(magic);
  pos = kMagic.size();
  if (size - pos < kRecordPrefixLength) fail(ctx, pos, "the file ends inside the Header record", kRecoverHint);
  ByteBuffer prefix(kRecordPrefixLength);
  source->read(pos, prefix);
  const auto opcode = std::to_integer<std::uint8_t>(prefix[0]);
  if (opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
    fail(ctx, pos, fmt::format("the first record is a {}, not a Header", opcode_name(opcode)));
  }
  const std::uint64_t length = load_le(std::span<const std::byte>(prefix).subspan(1, 8));
  const ByteBuffer content = detail::read_range(*source, pos + kRecordPrefixLength, length, options.max_record_bytes,
                                                ctx, "Header record");
  header = std::get<Header>(detail::parse_record(opcode, content, pos + kRecordPrefixLength, ctx, options.validate_crcs));
  data_crc = detail::crc32_update(data_crc, prefix);
  data_crc = detail::crc32_update(data_crc, content);
  pos += kRecordPrefixLength + length;
  status.valid_end_offset = pos;
}

std::optional<StreamRecord> StreamReader::Impl::stop(std::uint64_t at, const std::string& reason) {
  if (!options.allow_truncation) fail(context(), at, reason, kRecoverHint);
  done = true;
  status.truncated = true;
  status.truncation_reason = fmt::format("{} (at byte offset {})", reason, at);
  return std::nullopt;
}

void StreamReader::Impl::remember(const Record& record, const ParseContext& ctx, std::uint64_t at) {
  if (const auto* schema = std::get_if<Schema>(&record)) {
    if (schema->id != 0) schemas.try_emplace(schema->id, *schema);
  } else if (const auto* channel = std::get_if<Channel>(&record)) {
    if (channel->schema_id != 0 && !schemas.contains(channel->schema_id)) {
      fail(ctx, at, fmt::format("Channel '{}' refers to schema id {} before any Schema record with that id",
                                channel->topic, channel->schema_id));
    }
    channels.try_emplace(channel->id, *channel);
  } else if (const auto* message = std::get_if<Message>(&record)) {
    if (!channels.contains(message->channel_id)) {
      fail(ctx, at, fmt::format("Message on channel id {} before any Channel record with that id",
                                message->channel_id));
    }
  }
}

std::optional<StreamRecord> StreamReader::Impl::next() {
  if (!pending.empty()) {
    StreamRecord record = std::move(pending.front());
    pending.pop_front();
    return record;
  }
  const ParseContext ctx = context();
  while (!done) {
    const std::uint64_t size = source->size();
    const std::uint64_t at = pos;
    const std::uint64_t left = size - at;
    if (left == 0) return stop(at, "the file ends without a Footer record");
    if (left < kRecordPrefixLength) {
      return stop(at, fmt::format("the file ends inside a record prefix ({} bytes left)", left));
    }
    ByteBuffer prefix(kRecordPrefixLength);
    source->read(at, prefix);
    const auto opcode = std::to_integer<std::uint8_t>(prefix[0]);
    const std::uint64_t length = load_le(std::span<const std::byte>(prefix).subspan(1, 8));
    if (length > left - kRecordPrefixLength) {
      return stop(at, fmt::format("{} record of content length {} extends past the end of the file ({} bytes left)",
                                  opcode_name(opcode), length, left - kRecordPrefixLength));
    }
    if (length > options.max_record_bytes) {
      return stop(at, fmt::format("{} record of content length {} exceeds the reader's limit of {} bytes "
                                  "(ReaderOptions::max_record_bytes)",
                                  opcode_name(opcode), length, options.max_record_bytes));
    }
    ByteBuffer content(static_cast<std::size_t>(length));
    source->read(at + kRecordPrefixLength, content);
    const std::uint64_t end = at + kRecordPrefixLength + length;

    const bool is_data_end = opcode == static_cast<std::uint8_t>(Opcode::kDataEnd);
    if (in_data_section && !is_data_end) {
      data_crc = detail::crc32_update(data_crc, prefix);
      data_crc = detail::crc32_update(data_crc, content);
    }

    Record record;
    std::deque<StreamRecord> expanded;
    const bool is_chunk = opcode == static_cast<std::uint8_t>(Opcode::kChunk);
    // A chunk that fails half-way must not leave its schemas and channels behind.
    std::map<SchemaId, Schema> schemas_before;
    std::map<ChannelId, Channel> channels_before;
    if (is_chunk) {
      schemas_before = schemas;
      channels_before = channels;
    }
    try {
      record = detail::parse_record(opcode, content, at + kRecordPrefixLength, ctx, options.validate_crcs);
      if (auto* chunk = std::get_if<Chunk>(&record)) {
        auto records = expand_chunk(*chunk, at, options, source->name());
        chunk->records = {};
        const ParseContext chunk_ctx{source->name(), at};
        for (auto& inner : records) {
          remember(inner.record, chunk_ctx, inner.offset_in_chunk);
          expanded.push_back({at, end - at, true, std::move(inner.record)});
        }
      } else {
        remember(record, ctx, at);
      }
    } catch (const InputError& error) {
      if (is_chunk) {
        schemas = std::move(schemas_before);
        channels = std::move(channels_before);
      }
      if (is_chunk && options.skip_corrupt_chunks) {
        status.corrupt_chunks_skipped += 1;
        status.bytes_skipped += end - at;
        pos = end;
        status.valid_end_offset = pos;
        continue;
      }
      if (!options.allow_truncation) throw;
      done = true;
      status.truncated = true;
      status.truncation_reason = error.message();
      return std::nullopt;
    }

    if (is_data_end && in_data_section) {
      in_data_section = false;
      const auto& data_end = std::get<DataEnd>(record);
      if (options.validate_crcs && data_end.data_section_crc != 0 && status.corrupt_chunks_skipped == 0 &&
          data_end.data_section_crc != data_crc) {
        return stop(at, fmt::format("DataEnd: data section CRC mismatch (file says 0x{:08X}, data has 0x{:08X})",
                                    data_end.data_section_crc, data_crc));
      }
    }
    pos = end;
    status.valid_end_offset = pos;
    if (std::holds_alternative<Chunk>(record)) status.chunks_read += 1;

    if (std::holds_alternative<Footer>(record)) {
      if (size - pos < kMagic.size()) return stop(pos, "the file ends before the closing magic");
      ByteBuffer magic(kMagic.size());
      source->read(pos, magic);
      if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
        return stop(pos, "bad closing magic after the Footer record");
      }
      pos += kMagic.size();
      status.valid_end_offset = pos;
      status.complete = true;
      done = true;
    }
    pending = std::move(expanded);
    return StreamRecord{at, end - at, false, std::move(record)};
  }
  return std::nullopt;
}

StreamReader::StreamReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StreamReader::~StreamReader() = default;
StreamReader::StreamReader(StreamReader&&) noexcept = default;
StreamReader& StreamReader::operator=(StreamReader&&) noexcept = default;

StreamReader StreamReader::open(const std::filesystem::path& path, StreamReaderOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->source = detail::open_file_source(path);
  impl->options = std::move(options);
  impl->start();
  return StreamReader(std::move(impl));
}

StreamReader StreamReader::from_memory(std::span<const std::byte> bytes, std::string name,
                                       StreamReaderOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->source = detail::memory_source(bytes, std::move(name));
  impl->options = std::move(options);
  impl->start();
  return StreamReader(std::move(impl));
}

const Header& StreamReader::header() const { return impl_->header; }
std::optional<StreamRecord> StreamReader::next_record() { return impl_->next(); }

std::optional<Message> StreamReader::next_message() {
  while (auto record = impl_->next()) {
    if (auto* message = std::get_if<Message>(&record->record)) return std::move(*message);
  }
  return std::nullopt;
}

const std::map<SchemaId, Schema>& StreamReader::schemas() const { return impl_->schemas; }
const std::map<ChannelId, Channel>& StreamReader::channels() const { return impl_->channels; }
const StreamStatus& StreamReader::status() const { return impl_->status; }

// =================================================================================================
// read_summary
// =================================================================================================

FileSummary read_summary(const std::filesystem::path& path, ReaderOptions options) {
  try {
    return IndexedReader::open(path, options).summary();
  } catch (const InputError&) {
    // Not finished, or a damaged index: fall back to streaming (which reports its own errors).
  }
  StreamReaderOptions stream_options;
  static_cast<ReaderOptions&>(stream_options) = options;
  stream_options.allow_truncation = true;
  auto reader = StreamReader::open(path, stream_options);
  FileSummary summary;
  summary.header = reader.header();
  std::map<ChannelId, std::uint64_t> counts;
  bool in_summary = false;
  while (auto record = reader.next_record()) {
    if (std::holds_alternative<DataEnd>(record->record)) in_summary = true;
    if (in_summary) continue;
    if (const auto* message = std::get_if<Message>(&record->record)) {
      const bool first = summary.message_count == 0;
      summary.message_start_time = first ? message->log_time : std::min(summary.message_start_time, message->log_time);
      summary.message_end_time = first ? message->log_time : std::max(summary.message_end_time, message->log_time);
      summary.message_count += 1;
      counts[message->channel_id] += 1;
    } else if (const auto* chunk = std::get_if<Chunk>(&record->record)) {
      summary.chunk_count += 1;
      summary.compressions.insert(chunk->compression);
    } else if (const auto* metadata = std::get_if<Metadata>(&record->record)) {
      MetadataIndex index;
      index.offset = record->offset;
      index.length = record->length;
      index.name = metadata->name;
      summary.metadata.push_back(std::move(index));
    } else if (const auto* attachment = std::get_if<Attachment>(&record->record)) {
      AttachmentIndex index;
      index.offset = record->offset;
      index.length = record->length;
      index.log_time = attachment->log_time;
      index.create_time = attachment->create_time;
      index.data_size = attachment->data.size();
      index.name = attachment->name;
      index.media_type = attachment->media_type;
      summary.attachments.push_back(std::move(index));
    }
  }
  summary.schemas = reader.schemas();
  for (const auto& [id, channel] : reader.channels()) {
    ChannelSummary entry;
    entry.channel = channel;
    const auto schema = summary.schemas.find(channel.schema_id);
    entry.schema_name = schema != summary.schemas.end() ? schema->second.name : std::string();
    entry.message_count = counts[id];
    summary.channels.emplace(id, std::move(entry));
  }
  summary.truncated = reader.status().truncated;
  return summary;
}

}  // namespace vtb::mcap
