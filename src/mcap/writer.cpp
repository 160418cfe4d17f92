#include "vtb/mcap/writer.hpp"

#include <unistd.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "compression.hpp"
#include "crc32.hpp"
#include "serialize.hpp"
#include "unique_file.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/version.hpp"

namespace vtb::mcap {

void WriterOptions::validate() const {
  constexpr std::uint64_t kMinChunk = 1024;
  constexpr std::uint64_t kMaxChunk = std::uint64_t{1} << 30;
  if (chunk_size_bytes < kMinChunk || chunk_size_bytes > kMaxChunk) {
    throw InputError(fmt::format("WriterOptions::chunk_size_bytes is {}; it must be in [{}, {}]", chunk_size_bytes,
                                 kMinChunk, kMaxChunk),
                     std::nullopt, "the default, 1 MiB, suits most recordings");
  }
  switch (compression) {
    case Compression::kNone:
      break;
    case Compression::kZstd:
      if (compression_level != 0 && (compression_level < ZSTD_minCLevel() || compression_level > ZSTD_maxCLevel())) {
        throw InputError(fmt::format("WriterOptions::compression_level {} is out of zstd's range [{}, {}]",
                                     compression_level, ZSTD_minCLevel(), ZSTD_maxCLevel()),
                         std::nullopt, "use 0 for the default level");
      }
      break;
    case Compression::kLz4:
      if (compression_level < -kMaxLz4Acceleration || compression_level > 12) {
        throw InputError(fmt::format("WriterOptions::compression_level {} is out of lz4's range [-{}, 12]",
                                     compression_level, kMaxLz4Acceleration),
                         std::nullopt, "use 0 for the default level");
      }
      break;
  }
}

struct Writer::State {
  std::filesystem::path path;
  WriterOptions options;
  detail::UniqueFile file;
  std::uint64_t offset = 0;
  std::uint32_t data_crc = 0;  ///< Running CRC of everything before DataEnd.
  bool closed = false;
  WriterSummary summary;

  std::vector<Schema> schemas;    ///< schemas[id - 1]
  std::vector<Channel> channels;  ///< channels[id - 1]
  std::set<SchemaId> data_section_schemas;  ///< schemas written outside chunks (with their first channel)
  std::map<ChannelId, std::uint64_t> channel_message_counts;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<AttachmentIndex> attachment_indexes;

  // The open chunk.
  ByteBuffer chunk_records;
  std::set<SchemaId> chunk_schemas;
  std::set<ChannelId> chunk_channels;
  std::map<ChannelId, MessageIndex> chunk_message_indexes;
  Timestamp chunk_start_time = 0;
  Timestamp chunk_end_time = 0;
  bool chunk_has_messages = false;

  ByteBuffer scratch;
  ByteBuffer compressed;  ///< The compressor's output, reused from chunk to chunk.

  void write_raw(std::span<const std::byte> bytes) {
    if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file.get()) != bytes.size()) {
      throw RuntimeError(fmt::format("{}: cannot write MCAP file: {}", path.string(), std::strerror(errno)));
    }
    offset += bytes.size();
  }
  /// Writes data-section bytes (covered by the DataEnd CRC).
  void write_data(std::span<const std::byte> bytes) {
    data_crc = detail::crc32_update(data_crc, bytes);
    write_raw(bytes);
  }

  void flush_file() {
    if (std::fflush(file.get()) != 0) {
      throw RuntimeError(fmt::format("{}: cannot flush MCAP file: {}", path.string(), std::strerror(errno)));
    }
    if (options.sync_on_chunk_close && ::fsync(::fileno(file.get())) != 0) {
      throw RuntimeError(fmt::format("{}: cannot fsync MCAP file: {}", path.string(), std::strerror(errno)));
    }
  }

  void require_open() const {
    if (closed) throw RuntimeError(fmt::format("{}: MCAP writer used after close()", path.string()));
  }

  void close_chunk() {
    if (!chunk_has_messages && chunk_records.empty()) return;
    Chunk header;
    header.message_start_time = chunk_has_messages ? chunk_start_time : 0;
    header.message_end_time = chunk_has_messages ? chunk_end_time : 0;
    header.uncompressed_size = chunk_records.size();
    header.uncompressed_crc = detail::crc32(chunk_records);
    header.compression = std::string(compression_name(options.compression));
    std::span<const std::byte> stored(chunk_records);
    if (options.compression != Compression::kNone) {
      const std::size_t size = detail::compress_into(options.compression, options.compression_level, chunk_records, compressed);
      stored = std::span<const std::byte>(compressed).first(size);
    }
    header.compressed_size = stored.size();

    ChunkIndex index;
    index.message_start_time = header.message_start_time;
    index.message_end_time = header.message_end_time;
    index.chunk_start_offset = offset;
    index.compression = header.compression;
    index.compressed_size = header.compressed_size;
    index.uncompressed_size = header.uncompressed_size;

    scratch.clear();
    detail::append_chunk_prefix(scratch, header);
    index.chunk_length = scratch.size() + stored.size();
    write_data(scratch);
    write_data(stored);  // straight from the compressor's buffer

    const std::uint64_t message_index_start = offset;
    scratch.clear();
    for (const auto& [channel_id, message_index] : chunk_message_indexes) {
      index.message_index_offsets[channel_id] = message_index_start + scratch.size();
      detail::append_record(scratch, message_index);
    }
    index.message_index_length = scratch.size();
    write_data(scratch);

    summary.chunk_count += 1;
    summary.uncompressed_chunk_bytes += header.uncompressed_size;
    summary.compressed_chunk_bytes += stored.size();
    chunk_indexes.push_back(std::move(index));

    chunk_records.clear();
    chunk_schemas.clear();
    chunk_channels.clear();
    chunk_message_indexes.clear();
    chunk_has_messages = false;
    flush_file();
  }
};

Writer::Writer(const std::filesystem::path& path, WriterOptions options) : state_(std::make_unique<State>()) {
  options.validate();
  state_->path = path;
  state_->options = std::move(options);
  state_->file.reset(std::fopen(path.string().c_str(), "wb"));
  if (!state_->file) {
    throw RuntimeError(fmt::format("{}: cannot create MCAP file: {}", path.string(), std::strerror(errno)));
  }
  state_->write_data(kMagic);
  ByteBuffer header;
  detail::append_record(header, Header{state_->options.profile, fmt::format("vtb {}", vtb::version())});
  state_->write_data(header);
  state_->flush_file();
}

Writer::~Writer() {
  if (state_ && !state_->closed) {
    try {
      close();
    } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw; close() reports errors.
    }
  }
}

Writer::Writer(Writer&&) noexcept = default;
Writer& Writer::operator=(Writer&&) noexcept = default;

const WriterOptions& Writer::options() const { return state_->options; }
const std::filesystem::path& Writer::path() const { return state_->path; }

SchemaId Writer::add_schema(std::string_view name, std::string_view encoding, std::span<const std::byte> data) {
  State& s = *state_;
  s.require_open();
  if (s.schemas.size() >= std::numeric_limits<SchemaId>::max()) {
    throw RuntimeError(fmt::format("{}: too many schemas (the MCAP limit is 65535)", s.path.string()));
  }
  Schema schema;
  schema.id = static_cast<SchemaId>(s.schemas.size() + 1);
  schema.name = name;
  schema.encoding = encoding;
  schema.data.assign(data.begin(), data.end());
  s.schemas.push_back(std::move(schema));
  s.summary.schema_count += 1;
  return s.schemas.back().id;
}

SchemaId Writer::add_schema(std::string_view name, std::string_view encoding, std::string_view data) {
  return add_schema(name, encoding, std::as_bytes(std::span<const char>(data.data(), data.size())));
}

ChannelId Writer::add_channel(std::string_view topic, std::string_view message_encoding, SchemaId schema_id,
                              const KeyValueMap& metadata) {
  State& s = *state_;
  s.require_open();
  if (schema_id > s.schemas.size()) {
    throw InputError(fmt::format("channel '{}': unknown schema id {} ({} schemas registered)", topic, schema_id,
                                 s.schemas.size()),
                     std::nullopt, "pass an id returned by add_schema(), or 0 for no schema");
  }
  if (s.channels.size() >= std::numeric_limits<ChannelId>::max()) {
    throw RuntimeError(fmt::format("{}: too many channels (the MCAP limit is 65535)", s.path.string()));
  }
  Channel channel;
  channel.id = static_cast<ChannelId>(s.channels.size() + 1);
  channel.schema_id = schema_id;
  channel.topic = topic;
  channel.message_encoding = message_encoding;
  channel.metadata = metadata;
  s.channels.push_back(std::move(channel));
  // Also written to the data section now (outside chunks, with its schema), so that a file cut short
  // still lists the channels that had no message yet.
  s.scratch.clear();
  if (schema_id != 0 && s.data_section_schemas.insert(schema_id).second) detail::append_record(s.scratch, s.schemas[schema_id - 1U]);
  detail::append_record(s.scratch, s.channels.back());
  s.write_data(s.scratch);
  s.channel_message_counts[s.channels.back().id] = 0;
  s.summary.channel_count += 1;
  return s.channels.back().id;
}

void Writer::write(ChannelId channel_id, Timestamp log_time, Timestamp publish_time, std::uint32_t sequence,
                   std::span<const std::byte> data) {
  State& s = *state_;
  s.require_open();
  if (channel_id == 0 || channel_id > s.channels.size()) {
    throw InputError(fmt::format("unknown channel id {} ({} channels registered)", channel_id, s.channels.size()),
                     std::nullopt, "pass an id returned by add_channel()");
  }
  if (s.chunk_has_messages && s.options.max_chunk_duration_ns > 0 && log_time >= s.chunk_start_time &&
      log_time - s.chunk_start_time >= s.options.max_chunk_duration_ns) {
    s.close_chunk();
  }
  const Channel& channel = s.channels[channel_id - 1U];
  if (!s.chunk_channels.contains(channel_id)) {
    if (channel.schema_id != 0 && !s.chunk_schemas.contains(channel.schema_id)) {
      detail::append_record(s.chunk_records, s.schemas[channel.schema_id - 1U]);
      s.chunk_schemas.insert(channel.schema_id);
    }
    detail::append_record(s.chunk_records, channel);
    s.chunk_channels.insert(channel_id);
  }
  auto& index = s.chunk_message_indexes[channel_id];
  index.channel_id = channel_id;
  index.records.push_back({log_time, s.chunk_records.size()});
  detail::append_message(s.chunk_records, channel_id, sequence, log_time, publish_time, data);

  if (!s.chunk_has_messages) {
    s.chunk_start_time = log_time;
    s.chunk_end_time = log_time;
    s.chunk_has_messages = true;
  } else {
    s.chunk_start_time = std::min(s.chunk_start_time, log_time);
    s.chunk_end_time = std::max(s.chunk_end_time, log_time);
  }
  if (s.summary.message_count == 0) {
    s.summary.message_start_time = log_time;
    s.summary.message_end_time = log_time;
  } else {
    s.summary.message_start_time = std::min(s.summary.message_start_time, log_time);
    s.summary.message_end_time = std::max(s.summary.message_end_time, log_time);
  }
  s.summary.message_count += 1;
  s.channel_message_counts[channel_id] += 1;

  if (s.chunk_records.size() >= s.options.chunk_size_bytes) s.close_chunk();
}

void Writer::write(ChannelId channel_id, Timestamp log_time, Timestamp publish_time, std::uint32_t sequence,
                   std::string_view data) {
  write(channel_id, log_time, publish_time, sequence, std::as_bytes(std::span<const char>(data.data(), data.size())));
}

void Writer::write_metadata(std::string_view name, const KeyValueMap& metadata) {
  State& s = *state_;
  s.require_open();
  MetadataIndex index;
  index.offset = s.offset;
  index.name = name;
  s.scratch.clear();
  detail::append_record(s.scratch, Metadata{std::string(name), metadata});
  index.length = s.scratch.size();
  s.write_data(s.scratch);
  s.metadata_indexes.push_back(std::move(index));
  s.summary.metadata_count += 1;
}

void Writer::write_attachment(std::string_view name, std::string_view media_type, Timestamp log_time,
                              Timestamp create_time, std::span<const std::byte> data) {
  State& s = *state_;
  s.require_open();
  Attachment attachment;
  attachment.log_time = log_time;
  attachment.create_time = create_time;
  attachment.name = name;
  attachment.media_type = media_type;
  attachment.data.assign(data.begin(), data.end());
  AttachmentIndex index;
  index.offset = s.offset;
  index.log_time = log_time;
  index.create_time = create_time;
  index.data_size = data.size();
  index.name = name;
  index.media_type = media_type;
  s.scratch.clear();
  detail::append_attachment(s.scratch, attachment);
  index.length = s.scratch.size();
  s.write_data(s.scratch);
  s.attachment_indexes.push_back(std::move(index));
  s.summary.attachment_count += 1;
}

void Writer::flush() {
  state_->require_open();
  state_->close_chunk();
  state_->flush_file();
}

WriterSummary Writer::close() {
  State& s = *state_;
  if (s.closed) return s.summary;
  try {
    return finish();
  } catch (...) {
    s.closed = true;  // a half-written summary cannot be repaired; do not try again from the destructor
    s.file.reset();
    throw;
  }
}

WriterSummary Writer::finish() {
  State& s = *state_;
  s.close_chunk();

  ByteBuffer out;
  detail::append_record(out, DataEnd{s.data_crc});
  s.write_raw(out);

  // Summary section, grouped by opcode; every group gets a SummaryOffset.
  const std::uint64_t summary_start = s.offset;
  std::uint32_t summary_crc = 0;
  std::vector<SummaryOffset> offsets;
  auto write_group = [&](Opcode opcode, const ByteBuffer& records) {
    if (records.empty()) return;
    offsets.push_back({static_cast<std::uint8_t>(opcode), s.offset, records.size()});
    summary_crc = detail::crc32_update(summary_crc, records);
    s.write_raw(records);
  };

  ByteBuffer group;
  for (const auto& schema : s.schemas) detail::append_record(group, schema);
  write_group(Opcode::kSchema, group);
  group.clear();
  for (const auto& channel : s.channels) detail::append_record(group, channel);
  write_group(Opcode::kChannel, group);
  group.clear();
  Statistics statistics;
  statistics.message_count = s.summary.message_count;
  statistics.schema_count = static_cast<std::uint16_t>(s.schemas.size());
  statistics.channel_count = static_cast<std::uint32_t>(s.channels.size());
  statistics.attachment_count = static_cast<std::uint32_t>(s.attachment_indexes.size());
  statistics.metadata_count = static_cast<std::uint32_t>(s.metadata_indexes.size());
  statistics.chunk_count = static_cast<std::uint32_t>(s.chunk_indexes.size());
  statistics.message_start_time = s.summary.message_start_time;
  statistics.message_end_time = s.summary.message_end_time;
  statistics.channel_message_counts = s.channel_message_counts;
  detail::append_record(group, statistics);
  write_group(Opcode::kStatistics, group);
  group.clear();
  for (const auto& index : s.chunk_indexes) detail::append_record(group, index);
  write_group(Opcode::kChunkIndex, group);
  group.clear();
  for (const auto& index : s.metadata_indexes) detail::append_record(group, index);
  write_group(Opcode::kMetadataIndex, group);
  group.clear();
  for (const auto& index : s.attachment_indexes) detail::append_record(group, index);
  write_group(Opcode::kAttachmentIndex, group);

  const std::uint64_t summary_offset_start = s.offset;
  group.clear();
  for (const auto& offset : offsets) detail::append_record(group, offset);
  summary_crc = detail::crc32_update(summary_crc, group);
  s.write_raw(group);

  // The summary CRC also covers the footer up to its CRC field.
  out.clear();
  detail::append_record(out, Footer{summary_start, summary_offset_start, 0});
  summary_crc = detail::crc32_update(summary_crc, std::span<const std::byte>(out).first(out.size() - 4));
  out.clear();
  detail::append_record(out, Footer{summary_start, summary_offset_start, summary_crc});
  out.insert(out.end(), kMagic.begin(), kMagic.end());
  s.write_raw(out);
  s.flush_file();
  std::FILE* file = s.file.release();
  s.closed = true;
  if (std::fclose(file) != 0) {
    throw RuntimeError(fmt::format("{}: cannot close MCAP file: {}", s.path.string(), std::strerror(errno)));
  }
  s.summary.file_bytes = s.offset;
  return s.summary;
}

}  // namespace vtb::mcap
