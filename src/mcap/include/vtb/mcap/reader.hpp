#pragma once
// MCAP readers.
//
// * IndexedReader: footer -> summary section -> chunk indexes; reads only the chunks a query needs
//   and returns messages in log-time order, optionally filtered by topic and time range. Needs a
//   finished file (one with a summary section).
// * StreamReader: record by record from the start; needs no index and reads truncated files
//   (a recording whose process was killed) up to their last complete record.
// * read_summary(): channels, schemas, counts, time range, compressions, metadata and attachment
//   listings — from the index when there is one, by streaming otherwise.
// * recover(): streams a damaged file and writes a valid, fully indexed copy of everything intact.
//
// Every problem with a file — truncation, bad CRC, impossible lengths, unsupported compression —
// throws vtb::InputError whose message names the file and the byte offset. Unknown record opcodes
// are skipped, as the specification requires. Every length is checked against the bytes that
// really remain before anything is allocated, and decompressed chunks are capped at their stated
// size and ReaderOptions::max_record_bytes, so hostile files cannot make the readers crash or
// allocate without bound.
//
// Ownership: readers own their file (or reference caller-owned memory for from_memory(), which must
// outlive the reader). Readers are movable, not copyable, not thread-safe. A MessageCursor
// references its IndexedReader and must not outlive it.

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "vtb/mcap/records.hpp"
#include "vtb/mcap/writer.hpp"

namespace vtb::mcap {

struct ReaderOptions {
  /// Check the chunk, attachment, summary and (streaming) data-section CRCs when the file has them.
  bool validate_crcs = true;
  /// Largest record, and largest decompressed chunk, the reader accepts [bytes]; larger ones are
  /// an error. Bounds memory use on hostile files.
  std::uint64_t max_record_bytes = std::uint64_t{1} << 30;

  /// Throws vtb::InputError naming the offending field.
  void validate() const;
};

struct StreamReaderOptions : ReaderOptions {
  /// Stop quietly at an incomplete last record or a missing footer (status().truncated tells),
  /// instead of throwing. Also stops, instead of throwing, at the first record that cannot be read.
  bool allow_truncation = false;
  /// Skip a complete Chunk whose data is corrupt (bad CRC, bad compression, bad inner records)
  /// instead of throwing; status() counts them.
  bool skip_corrupt_chunks = false;
  /// After bytes that do not read as a record (an impossible length, the invalid opcode 0x00, a
  /// record that does not parse, a damaged Header), scan forward to the next offset where a valid
  /// record starts and go on from there instead of stopping. A candidate must have a length that
  /// fits and parse; a Chunk must also pass its CRC or be followed by another plausible record,
  /// any other record must be followed by one (or end the file). status().damage lists what was
  /// skipped. Implies skip_corrupt_chunks.
  bool resync = false;
};

/// Which messages an IndexedReader query returns.
struct MessageFilter {
  std::vector<std::string> topics;  ///< Empty = every topic.
  Timestamp start_time = 0;         ///< Inclusive log-time bound [ns].
  Timestamp end_time = std::numeric_limits<Timestamp>::max();  ///< Inclusive log-time bound [ns].
};

struct ChannelSummary {
  Channel channel;
  std::string schema_name;  ///< "" if the channel has no schema.
  std::uint64_t message_count = 0;
};

/// Bytes of a file that a StreamReader skipped (skip_corrupt_chunks, resync).
struct DamagedRange {
  std::uint64_t offset = 0;  ///< File offset of the first byte skipped.
  std::uint64_t length = 0;  ///< Bytes skipped.
  bool chunk = false;        ///< A complete Chunk record whose data is corrupt (else bytes that are no record).
  std::string reason;        ///< What was wrong there, with the byte offset.
};

/// What a file contains.
struct FileSummary {
  Header header;
  std::map<SchemaId, Schema> schemas;
  std::map<ChannelId, ChannelSummary> channels;
  std::uint64_t message_count = 0;
  Timestamp message_start_time = 0;  ///< Earliest log time; 0 if there are no messages.
  Timestamp message_end_time = 0;    ///< Latest log time; 0 if there are no messages.
  std::set<std::string> compressions;  ///< Chunk compressions used ("" = uncompressed).
  std::uint64_t chunk_count = 0;
  std::vector<ChunkIndex> chunk_indexes;  ///< Empty when the summary was built by streaming.
  std::vector<MetadataIndex> metadata;
  std::vector<AttachmentIndex> attachments;
  bool from_index = false;  ///< Read from the summary section (else by streaming the data section).
  bool truncated = false;   ///< The file ends early (see StreamStatus::truncated); only when streamed.
  bool corrupt = false;     ///< Damaged records were skipped (see StreamStatus::corrupt); only when streamed.
  std::vector<DamagedRange> damage;  ///< The damaged ranges skipped (StreamStatus::damage).
  std::uint64_t damaged_ranges = 0;  ///< How many (the list stops at kMaxListedDamage).
  std::uint64_t damaged_bytes = 0;   ///< Bytes in them.
  /// Why the summary section could not be used although the file is complete (a bad summary CRC,
  /// a damaged index...): "" when from_index or when the file is unfinished.
  std::string index_problem;
};

class MessageCursor;

class IndexedReader {
 public:
  /// Reads magic, header, footer and the whole summary section. Throws vtb::InputError if the file
  /// is not a finished MCAP file (use StreamReader or recover() for those).
  static IndexedReader open(const std::filesystem::path& path, ReaderOptions options = {});
  /// The same for bytes in memory; `name` stands for the path in error messages.
  static IndexedReader from_memory(std::span<const std::byte> bytes, std::string name = "<memory>",
                                   ReaderOptions options = {});

  ~IndexedReader();
  IndexedReader(IndexedReader&&) noexcept;
  IndexedReader& operator=(IndexedReader&&) noexcept;
  IndexedReader(const IndexedReader&) = delete;
  IndexedReader& operator=(const IndexedReader&) = delete;

  [[nodiscard]] const FileSummary& summary() const;
  /// Throws vtb::InputError if the file has no channel `id`.
  [[nodiscard]] const Channel& channel(ChannelId id) const;

  /// Messages in log-time order (ties in file order), read chunk by chunk as the cursor advances.
  /// Messages outside chunks are not indexed and not returned (StreamReader returns them).
  [[nodiscard]] MessageCursor messages(MessageFilter filter = {});
  /// All messages of messages(filter), in a vector.
  [[nodiscard]] std::vector<Message> read_messages(const MessageFilter& filter = {});

  [[nodiscard]] Metadata read_metadata(const MetadataIndex& index);
  /// Checks the attachment CRC if ReaderOptions::validate_crcs.
  [[nodiscard]] Attachment read_attachment(const AttachmentIndex& index);

  struct Impl;

 private:
  explicit IndexedReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// A lazy, log-time ordered query over an IndexedReader. Holds at most the decoded messages of the
/// chunks that overlap in time with the current position.
class MessageCursor {
 public:
  ~MessageCursor();
  MessageCursor(MessageCursor&&) noexcept;
  MessageCursor& operator=(MessageCursor&&) noexcept;
  MessageCursor(const MessageCursor&) = delete;
  MessageCursor& operator=(const MessageCursor&) = delete;

  /// The next message, or nullopt when the query is exhausted.
  std::optional<Message> next();

 private:
  friend class IndexedReader;
  struct State;
  explicit MessageCursor(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

/// A record as the StreamReader met it.
struct StreamRecord {
  std::uint64_t offset = 0;  ///< File offset of the record; for records inside a chunk, of the chunk.
  std::uint64_t length = 0;  ///< Whole record (opcode + length + content); for records in a chunk, the chunk's.
  bool in_chunk = false;     ///< Expanded from a chunk's records.
  /// For a Chunk the record comes with empty `records`, right before the records it contained.
  Record record;
};

/// How far a StreamReader got. A file can be truncated and corrupt at once.
struct StreamStatus {
  bool complete = false;   ///< Footer and closing magic read.
  /// The file ends early: inside a record or before its Footer (what a killed recorder leaves).
  bool truncated = false;
  /// Some bytes are not readable records: corrupt chunks, impossible lengths, invalid opcodes,
  /// records that do not parse (skipped, listed in `damage`, or where reading stopped).
  bool corrupt = false;
  /// Reading stopped (allow_truncation) before the end of the file, at `valid_end_offset`.
  bool stopped = false;
  std::string stop_reason;             ///< Why reading stopped early, with the byte offset ("" if it did not).
  std::uint64_t valid_end_offset = 0;  ///< End of the last complete record read.
  std::uint64_t file_bytes = 0;
  std::uint64_t chunks_read = 0;            ///< Chunks expanded successfully.
  std::uint64_t corrupt_chunks_skipped = 0; ///< With skip_corrupt_chunks (or resync).
  std::uint64_t bytes_skipped = 0;          ///< Bytes of all skipped ranges (corrupt chunks and resync gaps).
  /// Messages of the skipped chunks, as the MessageIndex records after them count them (a lower
  /// bound of what was lost: the bytes skipped by resync may have held more).
  std::uint64_t messages_lost = 0;
  std::uint64_t damaged_ranges = 0;  ///< How many ranges were skipped.
  std::vector<DamagedRange> damage;  ///< The first kMaxListedDamage of them, in file order.
};

/// How many damaged ranges StreamStatus::damage lists (the count goes on).
inline constexpr std::size_t kMaxListedDamage = 100;

class StreamReader {
 public:
  /// Reads the magic and the Header record. Throws vtb::InputError for an empty file, bad magic or
  /// a missing header.
  static StreamReader open(const std::filesystem::path& path, StreamReaderOptions options = {});
  static StreamReader from_memory(std::span<const std::byte> bytes, std::string name = "<memory>",
                                  StreamReaderOptions options = {});

  ~StreamReader();
  StreamReader(StreamReader&&) noexcept;
  StreamReader& operator=(StreamReader&&) noexcept;
  StreamReader(const StreamReader&) = delete;
  StreamReader& operator=(const StreamReader&) = delete;

  [[nodiscard]] const Header& header() const;

  /// The next record in file order (chunks expanded), or nullopt at the end.
  std::optional<StreamRecord> next_record();
  /// The next Message record (inside or outside chunks), or nullopt at the end.
  std::optional<Message> next_message();

  /// Schemas and channels seen so far.
  [[nodiscard]] const std::map<SchemaId, Schema>& schemas() const;
  [[nodiscard]] const std::map<ChannelId, Channel>& channels() const;
  [[nodiscard]] const StreamStatus& status() const;

  struct Impl;

 private:
  explicit StreamReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Summary of `path`: from its summary section if it has a valid one, otherwise by streaming the
/// whole file (tolerating truncation; FileSummary::truncated tells).
[[nodiscard]] FileSummary read_summary(const std::filesystem::path& path, ReaderOptions options = {});

struct RecoveryOptions {
  /// How the recovered file is written. Chunks are re-encoded, so the compression may differ from
  /// the input's.
  WriterOptions writer;
};

struct RecoverySummary {
  std::uint64_t messages_kept = 0;
  std::uint64_t chunks_kept = 0;     ///< Complete, valid chunks of the input.
  std::uint64_t chunks_dropped = 0;  ///< Complete chunks dropped because their data was corrupt.
  std::uint64_t metadata_kept = 0;
  std::uint64_t attachments_kept = 0;
  std::uint64_t bytes_dropped = 0;   ///< Input bytes not recovered (damaged ranges + the tail).
  std::uint64_t input_bytes = 0;
  bool input_was_complete = false;   ///< The input had its footer and closing magic.
  bool input_was_truncated = false;  ///< The input ends early (StreamStatus::truncated).
  bool input_was_corrupt = false;    ///< Damaged ranges were skipped (StreamStatus::corrupt).
  std::uint64_t damaged_ranges = 0;  ///< Ranges of the input skipped by resynchronising or as corrupt chunks.
  std::vector<DamagedRange> damage;  ///< The first kMaxListedDamage of them.
  /// Messages the input's own Statistics record counts, when its summary section is readable.
  std::optional<std::uint64_t> input_message_count;
  /// Messages known to be lost: input_message_count - messages_kept when the input's summary is
  /// readable, else those the MessageIndex records of dropped chunks count (a lower bound).
  std::uint64_t messages_lost = 0;
  bool messages_lost_exact = false;  ///< messages_lost comes from the input's summary.
  std::string stop_reason;           ///< Why reading stopped early ("" if it did not).
  WriterSummary output;
};

/// Streams `in_path` (resynchronising after damaged bytes on the next valid record), keeps every
/// complete and valid record (messages of intact chunks, schemas, channels, metadata,
/// attachments) and writes them as a valid, fully indexed file to `out_path`, through a
/// temporary file beside it that is renamed into place only when complete.
/// Throws vtb::InputError if `in_path` is not an MCAP file at all (no magic), if `out_path` is
/// the input, or if the input is damaged and not one message could be recovered (then nothing is
/// written).
RecoverySummary recover(const std::filesystem::path& in_path, const std::filesystem::path& out_path,
                        const RecoveryOptions& options = {});

}  // namespace vtb::mcap
