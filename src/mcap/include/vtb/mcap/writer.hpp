#pragma once
// MCAP writer: chunked, compressed, fully indexed files that the official MCAP tools read.
//
//   vtb::mcap::Writer writer("run.mcap", {});
//   const auto schema = writer.add_schema("vtb.Pose", "jsonschema", schema_text);
//   const auto channel = writer.add_channel("/rover/pose", "json", schema, {});
//   writer.write(channel, log_time_ns, publish_time_ns, sequence, payload_json);
//   const vtb::mcap::WriterSummary summary = writer.close();
//
// Layout written: magic, Header, data section (Chunks — each one self-contained, i.e. carrying
// the Schema and Channel records of the messages in it — each followed by its MessageIndex
// records; between chunks Metadata and Attachment records, and each Channel (with its Schema,
// the first time) as it is added, so that a truncated file still lists every channel that existed
// when it was cut), DataEnd with the data section CRC,
// summary section (Schemas, Channels, Statistics, ChunkIndexes, MetadataIndexes,
// AttachmentIndexes), SummaryOffsets, Footer, magic.
//
// Durability: a chunk is closed when it reaches `chunk_size_bytes` or spans more than
// `max_chunk_duration_ns` of log time; closing writes and flushes it to the file (and fsyncs if
// asked). A process killed mid-recording loses at most the open chunk; vtb::mcap::recover() turns
// the rest into a valid, indexed file.
//
// Ownership: the Writer owns its file. It is movable, not copyable. Not thread-safe.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "vtb/mcap/records.hpp"

namespace vtb::mcap {

/// Largest lz4 acceleration factor WriterOptions accepts (as compression_level = -this).
inline constexpr int kMaxLz4Acceleration = 64;

struct WriterOptions {
  /// Header profile: "" (none), a well-known profile, or "x-..." for a custom one.
  std::string profile;
  /// Chunk compression.
  Compression compression = Compression::kZstd;
  /// Compression level; 0 = the library default (zstd 3, lz4 fast). zstd: 1..22 (negative = faster);
  /// lz4: -kMaxLz4Acceleration..12 (negative = lz4's acceleration factor: faster, less compact;
  /// 3 and above selects LZ4-HC).
  int compression_level = 0;
  /// A chunk is closed once its uncompressed records reach this size [bytes]. Range 1 KiB .. 1 GiB.
  std::uint64_t chunk_size_bytes = 1024 * 1024;
  /// A chunk is closed before a message whose log time is this far past the chunk's first message
  /// [ns]; bounds what a killed recorder loses. 0 = no time limit.
  Timestamp max_chunk_duration_ns = 1'000'000'000;
  /// fsync() the file after every chunk (slower; survives power loss, not just process death).
  bool sync_on_chunk_close = false;

  /// Throws vtb::InputError naming the offending field.
  void validate() const;
};

/// What a closed writer wrote.
struct WriterSummary {
  std::uint64_t message_count = 0;
  std::uint64_t chunk_count = 0;
  std::uint64_t schema_count = 0;
  std::uint64_t channel_count = 0;
  std::uint64_t attachment_count = 0;
  std::uint64_t metadata_count = 0;
  Timestamp message_start_time = 0;     ///< Earliest log time; 0 if no messages.
  Timestamp message_end_time = 0;       ///< Latest log time; 0 if no messages.
  std::uint64_t uncompressed_chunk_bytes = 0;  ///< Sum of the chunks' uncompressed records.
  std::uint64_t compressed_chunk_bytes = 0;    ///< Sum of the chunks' records as stored.
  std::uint64_t file_bytes = 0;                ///< Size of the finished file.
};

class Writer {
 public:
  /// Creates (truncates) `path` and writes the magic and Header. Throws vtb::InputError for invalid
  /// options, vtb::RuntimeError if the file cannot be created.
  Writer(const std::filesystem::path& path, WriterOptions options);
  ~Writer();  ///< Closes the file if close() was not called (errors are then lost: call close()).
  Writer(Writer&&) noexcept;
  Writer& operator=(Writer&&) noexcept;
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Registers a schema; returns its id (1, 2, ...).
  SchemaId add_schema(std::string_view name, std::string_view encoding, std::span<const std::byte> data);
  SchemaId add_schema(std::string_view name, std::string_view encoding, std::string_view data);

  /// Registers a channel; `schema_id` 0 means "no schema", otherwise it must come from add_schema.
  /// Returns its id (1, 2, ...). Throws vtb::InputError for an unknown schema id.
  ChannelId add_channel(std::string_view topic, std::string_view message_encoding, SchemaId schema_id,
                        const KeyValueMap& metadata = {});

  /// Writes one message. Throws vtb::InputError for an unknown channel id, vtb::RuntimeError if the
  /// file cannot be written.
  void write(ChannelId channel_id, Timestamp log_time, Timestamp publish_time, std::uint32_t sequence,
             std::span<const std::byte> data);
  void write(ChannelId channel_id, Timestamp log_time, Timestamp publish_time, std::uint32_t sequence,
             std::string_view data);

  /// Writes a Metadata record (outside chunks, immediately).
  void write_metadata(std::string_view name, const KeyValueMap& metadata);

  /// Writes an Attachment record (outside chunks, immediately) with its CRC.
  void write_attachment(std::string_view name, std::string_view media_type, Timestamp log_time,
                        Timestamp create_time, std::span<const std::byte> data);

  /// Closes the open chunk now (writes and flushes it).
  void flush();

  /// Finishes the file: last chunk, DataEnd, summary, footer. Idempotent: later calls return the
  /// same summary. No other call is allowed after close().
  WriterSummary close();

  [[nodiscard]] const WriterOptions& options() const;
  [[nodiscard]] const std::filesystem::path& path() const;

 private:
  WriterSummary finish();

  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace vtb::mcap
