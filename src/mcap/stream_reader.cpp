// StreamReader: record by record from the start of the file, without the index.

#include <algorithm>
#include <deque>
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

using detail::fail;
using detail::kRecordPrefixLength;
using detail::kRecoverHint;
using detail::load_le;
using detail::ParseContext;

namespace {

/// One record as it is in the file, not parsed yet.
struct RawRecord {
  std::uint64_t offset = 0;
  std::uint8_t opcode = 0;
  ByteBuffer prefix;   ///< Opcode and content length.
  ByteBuffer content;

  [[nodiscard]] std::uint64_t end() const { return offset + kRecordPrefixLength + content.size(); }
};

}  // namespace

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

 private:
  enum class Parsed { kRecord, kSkipped, kStopped };

  /// Stops the stream (allow_truncation) or throws.
  std::nullopt_t stop(std::uint64_t at, const std::string& reason);
  /// The record at `pos`, or nullopt if the stream stopped there.
  std::optional<RawRecord> read_raw();
  /// Parses `raw` into `record`, a chunk's records into `expanded`. A record that cannot be read
  /// is skipped (a corrupt chunk, skip_corrupt_chunks), stops the stream (allow_truncation) or
  /// throws.
  Parsed parse(const RawRecord& raw, Record& record, std::deque<StreamRecord>& expanded);
  /// Keeps schemas and channels; checks that a record's schema or channel came before it.
  void remember(const Record& record, const ParseContext& ctx, std::uint64_t at);
  /// After the Footer: reads the closing magic; false if the stream stopped.
  bool read_closing_magic();
};

void StreamReader::Impl::start() {
  options.validate();
  const ParseContext ctx = context();
  const std::uint64_t size = source->size();
  status.file_bytes = size;
  detail::check_leading_magic(*source, ctx);
  data_crc = detail::crc32(kMagic);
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

std::nullopt_t StreamReader::Impl::stop(std::uint64_t at, const std::string& reason) {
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

std::optional<RawRecord> StreamReader::Impl::read_raw() {
  const std::uint64_t size = source->size();
  const std::uint64_t at = pos;
  const std::uint64_t left = size - at;
  if (left == 0) return stop(at, "the file ends without a Footer record");
  if (left < kRecordPrefixLength) {
    return stop(at, fmt::format("the file ends inside a record prefix ({} bytes left)", left));
  }
  RawRecord raw;
  raw.offset = at;
  raw.prefix.resize(kRecordPrefixLength);
  source->read(at, raw.prefix);
  raw.opcode = std::to_integer<std::uint8_t>(raw.prefix[0]);
  const std::uint64_t length = load_le(std::span<const std::byte>(raw.prefix).subspan(1, 8));
  if (length > left - kRecordPrefixLength) {
    return stop(at, fmt::format("{} record of content length {} extends past the end of the file ({} bytes left)",
                                opcode_name(raw.opcode), length, left - kRecordPrefixLength));
  }
  if (length > options.max_record_bytes) {
    return stop(at, fmt::format("{} record of content length {} exceeds the reader's limit of {} bytes "
                                "(ReaderOptions::max_record_bytes)",
                                opcode_name(raw.opcode), length, options.max_record_bytes));
  }
  raw.content.resize(static_cast<std::size_t>(length));
  source->read(at + kRecordPrefixLength, raw.content);
  return raw;
}

StreamReader::Impl::Parsed StreamReader::Impl::parse(const RawRecord& raw, Record& record,
                                                     std::deque<StreamRecord>& expanded) {
  const std::uint64_t at = raw.offset;
  const std::uint64_t end = raw.end();
  const bool is_chunk = raw.opcode == static_cast<std::uint8_t>(Opcode::kChunk);
  // A chunk that fails half-way must not leave its schemas and channels behind.
  std::map<SchemaId, Schema> schemas_before;
  std::map<ChannelId, Channel> channels_before;
  if (is_chunk) {
    schemas_before = schemas;
    channels_before = channels;
  }
  try {
    const ParseContext ctx = context();
    record = detail::parse_record(raw.opcode, raw.content, at + kRecordPrefixLength, ctx, options.validate_crcs);
    if (auto* chunk = std::get_if<Chunk>(&record)) {
      auto records = detail::expand_chunk(*chunk, at, options, source->name());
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
      return Parsed::kSkipped;
    }
    if (!options.allow_truncation) throw;
    done = true;
    status.truncated = true;
    status.truncation_reason = error.message();
    return Parsed::kStopped;
  }
  return Parsed::kRecord;
}

bool StreamReader::Impl::read_closing_magic() {
  if (source->size() - pos < kMagic.size()) {
    stop(pos, "the file ends before the closing magic");
    return false;
  }
  ByteBuffer magic(kMagic.size());
  source->read(pos, magic);
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
    stop(pos, "bad closing magic after the Footer record");
    return false;
  }
  pos += kMagic.size();
  status.valid_end_offset = pos;
  status.complete = true;
  done = true;
  return true;
}

std::optional<StreamRecord> StreamReader::Impl::next() {
  if (!pending.empty()) {
    StreamRecord record = std::move(pending.front());
    pending.pop_front();
    return record;
  }
  while (!done) {
    std::optional<RawRecord> raw = read_raw();
    if (!raw) return std::nullopt;
    const std::uint64_t at = raw->offset;
    const std::uint64_t end = raw->end();
    const bool is_data_end = raw->opcode == static_cast<std::uint8_t>(Opcode::kDataEnd);
    if (in_data_section && !is_data_end) {
      data_crc = detail::crc32_update(data_crc, raw->prefix);
      data_crc = detail::crc32_update(data_crc, raw->content);
    }
    Record record;
    std::deque<StreamRecord> expanded;
    const Parsed parsed = parse(*raw, record, expanded);
    if (parsed == Parsed::kSkipped) continue;
    if (parsed == Parsed::kStopped) return std::nullopt;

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
    if (std::holds_alternative<Footer>(record) && !read_closing_magic()) return std::nullopt;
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

}  // namespace vtb::mcap
