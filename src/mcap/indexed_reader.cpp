// IndexedReader: footer -> summary section -> chunk indexes -> the chunks a query needs.

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "byte_source.hpp"
#include "crc32.hpp"
#include "layout.hpp"
#include "parse.hpp"
#include "reader_common.hpp"
#include "vtb/core/error.hpp"
#include "vtb/mcap/reader.hpp"

namespace vtb::mcap {

using detail::ChunkRecord;
using detail::fail;
using detail::kRecordPrefixLength;
using detail::kRecoverHint;
using detail::load_le;
using detail::ParseContext;

namespace {

bool overlaps(Timestamp start, Timestamp end, const MessageFilter& filter) {
  return start <= filter.end_time && end >= filter.start_time;
}

/// The Footer record and where it is.
struct FooterRecord {
  Footer footer;
  std::uint64_t offset = 0;
  ByteBuffer bytes;  ///< The whole record (the summary CRC covers its first fields).
};

/// The records of the summary section that the summary keeps only after combining them.
struct SummaryRecords {
  std::map<ChannelId, Channel> channels;
  std::optional<Statistics> statistics;
};

}  // namespace

struct IndexedReader::Impl {
  std::unique_ptr<detail::ByteSource> source;
  ReaderOptions options;
  FileSummary summary;
  std::uint64_t header_end = 0;
  std::uint64_t data_end = 0;  ///< = summary start

  [[nodiscard]] ParseContext context() const { return {source->name(), std::nullopt}; }

  /// Reads magic, header, footer and the summary section into `summary`.
  void load();
  std::vector<ChunkRecord> load_chunk(const ChunkIndex& index);
  /// Reads a whole record [offset, offset + length) that must have `opcode`; returns its content.
  ByteBuffer read_record(std::uint64_t offset, std::uint64_t length, Opcode opcode, std::string_view what);

 private:
  /// Checks the file size and the closing magic and reads the Footer record before it.
  FooterRecord read_footer();
  /// Reads the Header record (summary.header) and sets header_end.
  void read_header(std::uint64_t footer_offset);
  /// Checks the footer's summary offsets and the summary CRC; sets data_end; returns the
  /// summary section's bytes (up to the footer).
  ByteBuffer read_summary_section(const FooterRecord& footer);
  /// Parses the records of the summary section (up to the summary offsets) into `summary`.
  SummaryRecords parse_summary_records(std::span<const std::byte> bytes, const FooterRecord& footer);
  /// summary.channels from the Channel records, with their schema names; the chunk statistics.
  void add_channels(std::map<ChannelId, Channel> channels);
  /// Message counts and time range from the Statistics record, or else by reading every chunk.
  void count_messages(const std::optional<Statistics>& statistics);
};

void IndexedReader::Impl::load() {
  options.validate();
  detail::check_leading_magic(*source, context());
  const FooterRecord footer = read_footer();
  read_header(footer.offset);
  const ByteBuffer summary_bytes = read_summary_section(footer);
  SummaryRecords records = parse_summary_records(summary_bytes, footer);
  add_channels(std::move(records.channels));
  count_messages(records.statistics);
}

FooterRecord IndexedReader::Impl::read_footer() {
  const ParseContext ctx = context();
  const std::uint64_t size = source->size();
  const std::uint64_t magic_size = kMagic.size();
  const std::uint64_t minimum = magic_size + kRecordPrefixLength + 8 + detail::kFooterRecordLength + magic_size;
  if (size < minimum) {
    fail(ctx, size, fmt::format("the file is only {} bytes long and ends before its footer", size), kRecoverHint);
  }
  ByteBuffer magic(kMagic.size());
  source->read(size - magic_size, magic);
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
    fail(ctx, size - magic_size, "no closing magic: the file is truncated or was not closed", kRecoverHint);
  }
  FooterRecord footer;
  footer.offset = size - magic_size - detail::kFooterRecordLength;
  footer.bytes.resize(detail::kFooterRecordLength);
  source->read(footer.offset, footer.bytes);
  if (std::to_integer<std::uint8_t>(footer.bytes[0]) != static_cast<std::uint8_t>(Opcode::kFooter) ||
      load_le(std::span<const std::byte>(footer.bytes).subspan(1, 8)) != 20) {
    fail(ctx, footer.offset, "no Footer record before the closing magic");
  }
  footer.footer = std::get<Footer>(detail::parse_record(
      static_cast<std::uint8_t>(Opcode::kFooter), std::span<const std::byte>(footer.bytes).subspan(kRecordPrefixLength),
      footer.offset + kRecordPrefixLength, ctx, options.validate_crcs));
  return footer;
}

void IndexedReader::Impl::read_header(std::uint64_t footer_offset) {
  const ParseContext ctx = context();
  const std::uint64_t magic_size = kMagic.size();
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
}

ByteBuffer IndexedReader::Impl::read_summary_section(const FooterRecord& footer_record) {
  const ParseContext ctx = context();
  const Footer& footer = footer_record.footer;
  const std::uint64_t footer_offset = footer_record.offset;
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
  ByteBuffer summary_bytes = detail::read_range(*source, footer.summary_start, footer_offset - footer.summary_start,
                                                options.max_record_bytes, ctx, "summary section");
  if (options.validate_crcs && footer.summary_crc != 0) {
    std::uint32_t crc = detail::crc32(summary_bytes);
    crc = detail::crc32_update(
        crc, std::span<const std::byte>(footer_record.bytes).first(detail::kFooterRecordLength - 4));
    if (crc != footer.summary_crc) {
      fail(ctx, footer_offset,
           fmt::format("summary CRC mismatch (footer says 0x{:08X}, summary has 0x{:08X})", footer.summary_crc, crc));
    }
  }
  return summary_bytes;
}

SummaryRecords IndexedReader::Impl::parse_summary_records(std::span<const std::byte> summary_bytes,
                                                          const FooterRecord& footer_record) {
  const ParseContext ctx = context();
  const Footer& footer = footer_record.footer;
  const std::uint64_t summary_end =
      footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_record.offset;
  SummaryRecords kept;
  std::size_t pos = 0;
  const auto records_length = static_cast<std::size_t>(summary_end - footer.summary_start);
  while (pos < records_length) {
    const std::uint64_t at = footer.summary_start + pos;
    const std::size_t left = records_length - pos;
    if (left < kRecordPrefixLength) fail(ctx, at, "incomplete record prefix at the end of the summary section");
    const auto opcode = std::to_integer<std::uint8_t>(summary_bytes[pos]);
    const std::uint64_t length = load_le(summary_bytes.subspan(pos + 1, 8));
    if (length > left - kRecordPrefixLength) {
      fail(ctx, at,
           fmt::format("{} record of content length {} extends past the end of the summary section",
                       opcode_name(opcode), length));
    }
    const auto content = summary_bytes.subspan(pos + kRecordPrefixLength, static_cast<std::size_t>(length));
    Record record = detail::parse_record(opcode, content, at + kRecordPrefixLength, ctx, options.validate_crcs);
    if (auto* schema = std::get_if<Schema>(&record)) {
      if (schema->id != 0) summary.schemas.try_emplace(schema->id, std::move(*schema));
    } else if (auto* channel = std::get_if<Channel>(&record)) {
      kept.channels.try_emplace(channel->id, std::move(*channel));
    } else if (auto* stats = std::get_if<Statistics>(&record)) {
      kept.statistics = std::move(*stats);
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
  return kept;
}

void IndexedReader::Impl::add_channels(std::map<ChannelId, Channel> channels) {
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
}

void IndexedReader::Impl::count_messages(const std::optional<Statistics>& statistics) {
  if (statistics) {
    summary.message_count = statistics->message_count;
    summary.message_start_time = statistics->message_start_time;
    summary.message_end_time = statistics->message_end_time;
    for (const auto& [id, count] : statistics->channel_message_counts) {
      const auto channel = summary.channels.find(id);
      if (channel != summary.channels.end()) channel->second.message_count = count;
    }
    return;
  }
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
  auto records = detail::expand_chunk(chunk, index.chunk_start_offset, options, source->name());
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

}  // namespace vtb::mcap
