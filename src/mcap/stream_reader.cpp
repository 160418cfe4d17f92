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
  bool lost_chunk_pending = false;  ///< The last record was a skipped chunk (or its MessageIndex).

  [[nodiscard]] ParseContext context() const { return {source->name(), std::nullopt}; }

  void start();
  std::optional<StreamRecord> next();

 private:
  enum class Parsed { kRecord, kSkipped, kStopped };

  /// Stops the stream (allow_truncation) or throws; `truncated`: the file ends early (else it is corrupt).
  std::nullopt_t stop(std::uint64_t at, const std::string& reason, bool truncated);
  /// Bytes from `at` are no record (`past_end`: a length runs past the end of the file). With
  /// resync, moves `pos` to the next valid record and returns true; otherwise (or if there is
  /// none) stops the stream and returns false.
  bool skip_damage(std::uint64_t at, const std::string& reason, bool past_end);
  void note_damage(std::uint64_t at, std::uint64_t length, bool chunk, std::string reason, bool skipped);
  static std::string with_offset(const std::string& reason, std::uint64_t at);
  /// The first offset >= `from` where a valid record starts (see StreamReaderOptions::resync).
  [[nodiscard]] std::optional<std::uint64_t> find_next_record(std::uint64_t from) const;
  /// Whether the record at `at` (whose length fits the file) parses and is followed by another.
  [[nodiscard]] bool valid_record_at(std::uint64_t at, std::uint8_t opcode, std::uint64_t length) const;
  /// Whether a record prefix with a known opcode and a length that fits is at `at` (or the file ends there).
  [[nodiscard]] bool plausible_prefix_at(std::uint64_t at) const;
  /// The record at `pos`, or nullopt if the stream stopped there.
  std::optional<RawRecord> read_raw();
  /// Parses `raw` into `record`, a chunk's records into `expanded`. A record that cannot be read
  /// is skipped (a corrupt chunk, skip_corrupt_chunks), stops the stream (allow_truncation) or
  /// throws.
  Parsed parse(const RawRecord& raw, Record& record, std::deque<StreamRecord>& expanded);
  /// Keeps schemas and channels; checks that a record's schema or channel came before it.
  void remember(const Record& record, const ParseContext& ctx, std::uint64_t at);
  /// After the Footer at `footer_at`: reads the closing magic; false if there is none (then the
  /// stream stopped, or with resync moved on to the next valid record: see `done`).
  bool read_closing_magic(std::uint64_t footer_at);
};

void StreamReader::Impl::start() {
  options.validate();
  if (options.resync) options.skip_corrupt_chunks = true;
  const ParseContext ctx = context();
  const std::uint64_t size = source->size();
  status.file_bytes = size;
  detail::check_leading_magic(*source, ctx);
  data_crc = detail::crc32(kMagic);
  pos = kMagic.size();
  try {
    if (size - pos < kRecordPrefixLength) fail(ctx, pos, "the file ends inside the Header record", kRecoverHint);
    ByteBuffer prefix(kRecordPrefixLength);
    source->read(pos, prefix);
    const auto opcode = std::to_integer<std::uint8_t>(prefix[0]);
    if (opcode != static_cast<std::uint8_t>(Opcode::kHeader)) {
      fail(ctx, pos, fmt::format("the first record is a {}, not a Header", opcode_name(opcode)));
    }
    const std::uint64_t length = load_le(std::span<const std::byte>(prefix).subspan(1, 8));
    const ByteBuffer content = detail::read_range(*source, pos + kRecordPrefixLength, length,
                                                  options.max_record_bytes, ctx, "Header record");
    header = std::get<Header>(
        detail::parse_record(opcode, content, pos + kRecordPrefixLength, ctx, options.validate_crcs));
    data_crc = detail::crc32_update(data_crc, prefix);
    data_crc = detail::crc32_update(data_crc, content);
    pos += kRecordPrefixLength + length;
    status.valid_end_offset = pos;
  } catch (const InputError& error) {
    if (!options.resync) throw;
    // A damaged Header: its fields are lost, the records after it need not be.
    header = {};
    status.valid_end_offset = pos;
    (void)skip_damage(pos, error.message(), false);
  }
}

std::nullopt_t StreamReader::Impl::stop(std::uint64_t at, const std::string& reason, bool truncated) {
  const bool located = reason.find("byte offset") != std::string::npos;  // a parser's message
  if (!options.allow_truncation) {
    if (located) throw InputError(reason, SourceLocation{source->name(), 0, 0}, kRecoverHint);
    fail(context(), at, reason, kRecoverHint);
  }
  done = true;
  status.stopped = true;
  (truncated ? status.truncated : status.corrupt) = true;
  status.stop_reason = with_offset(reason, at);
  return std::nullopt;
}

void StreamReader::Impl::note_damage(std::uint64_t at, std::uint64_t length, bool chunk, std::string reason,
                                     bool skipped) {
  status.corrupt = true;
  status.damaged_ranges += 1;
  if (skipped) status.bytes_skipped += length;
  if (status.damage.size() < kMaxListedDamage) status.damage.push_back({at, length, chunk, std::move(reason)});
}

bool StreamReader::Impl::skip_damage(std::uint64_t at, const std::string& reason, bool past_end) {
  lost_chunk_pending = false;
  if (!options.resync) {
    stop(at, reason, past_end);
    return false;
  }
  const std::optional<std::uint64_t> next_record = find_next_record(at + 1);
  if (!next_record) {
    // Nothing readable after `at`: a file cut inside its last record, or damage to the end.
    if (!past_end) note_damage(at, source->size() - at, false, with_offset(reason, at), false);
    stop(at, reason, past_end);
    return false;
  }
  note_damage(at, *next_record - at, false, with_offset(reason, at), true);
  pos = *next_record;
  return true;
}

std::string StreamReader::Impl::with_offset(const std::string& reason, std::uint64_t at) {
  if (reason.find("byte offset") != std::string::npos) return reason;
  return fmt::format("{} (at byte offset {})", reason, at);
}

namespace {
/// Opcodes a resynchronising reader accepts where the next record may start (a Header only
/// starts the file).
bool resync_opcode(std::uint8_t opcode) {
  return opcode >= static_cast<std::uint8_t>(Opcode::kFooter) && opcode <= static_cast<std::uint8_t>(Opcode::kDataEnd);
}
}  // namespace

bool StreamReader::Impl::plausible_prefix_at(std::uint64_t at) const {
  const std::uint64_t size = source->size();
  if (at == size) return true;  // the record before ends the file
  if (at > size || size - at < kRecordPrefixLength) return false;
  ByteBuffer prefix(kRecordPrefixLength);
  source->read(at, prefix);
  const std::uint64_t length = load_le(std::span<const std::byte>(prefix).subspan(1, 8));
  return resync_opcode(std::to_integer<std::uint8_t>(prefix[0])) && length <= size - at - kRecordPrefixLength &&
         length <= options.max_record_bytes;
}

bool StreamReader::Impl::valid_record_at(std::uint64_t at, std::uint8_t opcode, std::uint64_t length) const {
  const std::uint64_t size = source->size();
  ByteBuffer content(static_cast<std::size_t>(length));
  source->read(at + kRecordPrefixLength, content);
  Record record;
  try {
    record = detail::parse_record(opcode, content, at + kRecordPrefixLength, context(), options.validate_crcs);
  } catch (const InputError&) {
    return false;
  }
  const std::uint64_t end = at + kRecordPrefixLength + length;
  if (std::holds_alternative<Footer>(record)) {
    if (size - end != kMagic.size()) return false;
    ByteBuffer magic(kMagic.size());
    source->read(end, magic);
    return std::equal(magic.begin(), magic.end(), kMagic.begin());
  }
  if (const auto* message = std::get_if<Message>(&record); message && !channels.contains(message->channel_id)) {
    return false;
  }
  if (const auto* channel = std::get_if<Channel>(&record);
      channel && channel->schema_id != 0 && !schemas.contains(channel->schema_id)) {
    return false;
  }
  if (plausible_prefix_at(end)) return true;
  // A chunk followed by more damage: good if its records pass their CRC.
  const auto* chunk = std::get_if<Chunk>(&record);
  if (chunk == nullptr || chunk->uncompressed_crc == 0 || !options.validate_crcs) return false;
  try {
    (void)detail::expand_chunk(*chunk, at, options, source->name());
  } catch (const InputError&) {
    return false;
  }
  return true;
}

std::optional<std::uint64_t> StreamReader::Impl::find_next_record(std::uint64_t from) const {
  const std::uint64_t size = source->size();
  constexpr std::uint64_t kWindow = 64 * 1024;
  ByteBuffer window;
  for (std::uint64_t base = from; base < size && size - base >= kRecordPrefixLength; base += kWindow) {
    const std::uint64_t n = std::min(kWindow + kRecordPrefixLength - 1, size - base);
    window.resize(static_cast<std::size_t>(n));
    source->read(base, window);
    for (std::uint64_t i = 0; i < kWindow && i + kRecordPrefixLength <= n; ++i) {
      const auto opcode = std::to_integer<std::uint8_t>(window[static_cast<std::size_t>(i)]);
      if (!resync_opcode(opcode)) continue;
      const std::uint64_t at = base + i;
      const std::uint64_t length =
          load_le(std::span<const std::byte>(window).subspan(static_cast<std::size_t>(i) + 1, 8));
      if (length > size - at - kRecordPrefixLength || length > options.max_record_bytes) continue;
      if (valid_record_at(at, opcode, length)) return at;
    }
  }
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
  for (;;) {
    const std::uint64_t size = source->size();
    const std::uint64_t at = pos;
    const std::uint64_t left = size - at;
    if (left == 0) return stop(at, "the file ends without a Footer record", true);
    if (left < kRecordPrefixLength) {
      return stop(at, fmt::format("the file ends inside a record prefix ({} bytes left)", left), true);
    }
    RawRecord raw;
    raw.offset = at;
    raw.prefix.resize(kRecordPrefixLength);
    source->read(at, raw.prefix);
    raw.opcode = std::to_integer<std::uint8_t>(raw.prefix[0]);
    const std::uint64_t length = load_le(std::span<const std::byte>(raw.prefix).subspan(1, 8));
    std::string problem;
    bool past_end = false;
    if (raw.opcode == 0) {
      problem = "invalid record opcode 0x00 (zeroed or overwritten bytes)";
    } else if (length > left - kRecordPrefixLength) {
      past_end = true;
      problem = fmt::format("{} record of content length {} extends past the end of the file ({} bytes left)",
                            opcode_name(raw.opcode), length, left - kRecordPrefixLength);
    } else if (length > options.max_record_bytes) {
      problem = fmt::format("{} record of content length {} exceeds the reader's limit of {} bytes "
                            "(ReaderOptions::max_record_bytes)",
                            opcode_name(raw.opcode), length, options.max_record_bytes);
    }
    if (problem.empty()) {
      raw.content.resize(static_cast<std::size_t>(length));
      source->read(at + kRecordPrefixLength, raw.content);
      return raw;
    }
    if (!skip_damage(at, problem, past_end)) return std::nullopt;
  }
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
      note_damage(at, end - at, true, error.message(), true);
      pos = end;
      status.valid_end_offset = pos;
      lost_chunk_pending = true;  // the MessageIndex records after it count its messages
      return Parsed::kSkipped;
    }
    if (options.resync) return skip_damage(at, error.message(), false) ? Parsed::kSkipped : Parsed::kStopped;
    if (!options.allow_truncation) throw;
    done = true;
    status.stopped = true;
    status.corrupt = true;
    status.stop_reason = error.message();
    return Parsed::kStopped;
  }
  return Parsed::kRecord;
}

bool StreamReader::Impl::read_closing_magic(std::uint64_t footer_at) {
  // A Footer without the magic after it may be a damaged record that reads as one: with resync
  // the bytes after it are searched like any other damage.
  if (source->size() - pos < kMagic.size()) {
    (void)skip_damage(footer_at, fmt::format("the file ends before the closing magic (at byte offset {})", pos), true);
    return false;
  }
  ByteBuffer magic(kMagic.size());
  source->read(pos, magic);
  if (!std::equal(magic.begin(), magic.end(), kMagic.begin())) {
    (void)skip_damage(footer_at, fmt::format("bad closing magic after the Footer record (at byte offset {})", pos),
                      false);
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
      if (options.validate_crcs && data_end.data_section_crc != 0 && !status.corrupt &&
          data_end.data_section_crc != data_crc) {
        std::string problem = fmt::format("DataEnd: data section CRC mismatch (file says 0x{:08X}, data has 0x{:08X})",
                                          data_end.data_section_crc, data_crc);
        // With resync, damage the records did not show (or a damaged record that reads as a
        // DataEnd): noted, and reading goes on.
        if (!options.resync) return stop(at, problem, false);
        note_damage(at, 0, false, with_offset(problem, at), false);
      }
    }
    pos = end;
    status.valid_end_offset = pos;
    if (std::holds_alternative<Chunk>(record)) status.chunks_read += 1;
    if (const auto* index = std::get_if<MessageIndex>(&record); index && lost_chunk_pending) {
      status.messages_lost += index->records.size();
    } else {
      lost_chunk_pending = false;
    }
    if (std::holds_alternative<Footer>(record) && !read_closing_magic(at)) {
      if (done) return std::nullopt;
      continue;  // resynchronised after a record that only looked like the Footer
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

}  // namespace vtb::mcap
