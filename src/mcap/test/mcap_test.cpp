// Contract tests of the MCAP writer, readers and recovery.

#include <gtest/gtest.h>
#include <zlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "compression.hpp"  // white-box: crafting hostile files
#include "crc32.hpp"
#include "layout.hpp"
#include "serialize.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/version.hpp"
#include "vtb/mcap/reader.hpp"
#include "vtb/mcap/writer.hpp"

namespace vtb::mcap {
namespace {

namespace fs = std::filesystem;

class McapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = fmt::format("vtb_mcap_{}_{}_{}", ::getpid(), info->test_suite_name(), info->name());
    std::replace(name.begin(), name.end(), '/', '_');
    dir_ = fs::temp_directory_path() / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  [[nodiscard]] fs::path path(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

ByteBuffer read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto* begin = reinterpret_cast<const std::byte*>(text.data());
  return {begin, begin + text.size()};
}

void write_file(const fs::path& path, std::span<const std::byte> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

std::string payload_for(std::uint64_t i) { return fmt::format(R"({{"i":{},"pad":"{}"}})", i, std::string(i % 37, 'x')); }

/// Writes `count` messages round-robin on 3 topics, 10 ms apart, plus one metadata record and one
/// attachment.
WriterSummary write_sample(const fs::path& file, std::uint64_t count, WriterOptions options) {
  Writer writer(file, options);
  const auto schema = writer.add_schema("vtb.Pose", "jsonschema", std::string_view(R"({"type":"object"})"));
  const ChannelId a = writer.add_channel("/a", "json", schema, {{"frame", "world"}});
  const ChannelId b = writer.add_channel("/b", "json", schema);
  const ChannelId c = writer.add_channel("/c", "json", 0);
  const ChannelId ids[] = {a, b, c};
  writer.write_metadata("run", {{"seed", "7"}, {"scenario", "mars"}});
  writer.write_attachment("notes.txt", "text/plain", 5, 6, std::as_bytes(std::span<const char>("hello", 5)));
  for (std::uint64_t i = 0; i < count; ++i) {
    writer.write(ids[i % 3], 1000 + i * 10'000'000ULL, 2000 + i, static_cast<std::uint32_t>(i), payload_for(i));
  }
  return writer.close();
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& error) {
    return error.what();
  } catch (const std::exception& error) {
    return std::string("NOT AN InputError: ") + error.what();
  }
  return "NO ERROR";
}

std::vector<Message> stream_messages(const fs::path& file, StreamReaderOptions options = {}) {
  auto reader = StreamReader::open(file, options);
  std::vector<Message> out;
  while (auto message = reader.next_message()) out.push_back(std::move(*message));
  return out;
}

// ---- Round trips ---------------------------------------------------------------------------------

class McapRoundTrip : public McapTest, public ::testing::WithParamInterface<Compression> {};

TEST_P(McapRoundTrip, IndexedAndStreamReadersReturnWhatWasWritten) {
  WriterOptions options;
  options.compression = GetParam();
  options.chunk_size_bytes = 4096;
  const auto file = path("round_trip.mcap");
  const WriterSummary written = write_sample(file, 1000, options);
  EXPECT_EQ(written.message_count, 1000U);
  EXPECT_GT(written.chunk_count, 5U);
  EXPECT_EQ(written.channel_count, 3U);
  EXPECT_EQ(written.file_bytes, fs::file_size(file));

  auto reader = IndexedReader::open(file);
  const FileSummary& summary = reader.summary();
  EXPECT_TRUE(summary.from_index);
  EXPECT_EQ(summary.header.library, fmt::format("vtb {}", vtb::version()));
  EXPECT_EQ(summary.message_count, 1000U);
  EXPECT_EQ(summary.chunk_count, written.chunk_count);
  EXPECT_EQ(summary.compressions, std::set<std::string>{std::string(compression_name(GetParam()))});
  EXPECT_EQ(summary.message_start_time, 1000U);
  EXPECT_EQ(summary.message_end_time, 1000U + 999 * 10'000'000ULL);
  ASSERT_EQ(summary.channels.size(), 3U);
  EXPECT_EQ(summary.channels.at(1).channel.topic, "/a");
  EXPECT_EQ(summary.channels.at(1).channel.metadata.at("frame"), "world");
  EXPECT_EQ(summary.channels.at(1).schema_name, "vtb.Pose");
  EXPECT_EQ(summary.channels.at(1).message_count, 334U);
  EXPECT_EQ(summary.channels.at(3).schema_name, "");
  ASSERT_EQ(summary.metadata.size(), 1U);
  EXPECT_EQ(reader.read_metadata(summary.metadata[0]).metadata.at("scenario"), "mars");
  ASSERT_EQ(summary.attachments.size(), 1U);
  const Attachment attachment = reader.read_attachment(summary.attachments[0]);
  EXPECT_EQ(attachment.name, "notes.txt");
  EXPECT_EQ(attachment.data.size(), 5U);
  EXPECT_EQ(attachment.log_time, 5U);

  const auto messages = reader.read_messages();
  ASSERT_EQ(messages.size(), 1000U);
  for (std::uint64_t i = 0; i < messages.size(); ++i) {
    EXPECT_EQ(messages[i].sequence, i);
    EXPECT_EQ(messages[i].log_time, 1000 + i * 10'000'000ULL);
    EXPECT_EQ(messages[i].publish_time, 2000 + i);
    EXPECT_EQ(messages[i].channel_id, i % 3 + 1);
    EXPECT_EQ(messages[i].data_as_string(), payload_for(i));
  }

  auto stream = StreamReader::open(file);
  std::uint64_t count = 0;
  bool saw_chunk = false, saw_metadata = false, saw_attachment = false, saw_data_end = false;
  while (auto record = stream.next_record()) {
    if (const auto* message = std::get_if<Message>(&record->record)) {
      EXPECT_TRUE(record->in_chunk);
      EXPECT_EQ(message->data_as_string(), payload_for(count));
      ++count;
    }
    saw_chunk |= std::holds_alternative<Chunk>(record->record);
    saw_metadata |= std::holds_alternative<Metadata>(record->record);
    saw_attachment |= std::holds_alternative<Attachment>(record->record);
    saw_data_end |= std::holds_alternative<DataEnd>(record->record);
  }
  EXPECT_EQ(count, 1000U);
  EXPECT_TRUE(saw_chunk && saw_metadata && saw_attachment && saw_data_end);
  EXPECT_TRUE(stream.status().complete);
  EXPECT_FALSE(stream.status().truncated);
  EXPECT_EQ(stream.status().valid_end_offset, fs::file_size(file));
  EXPECT_EQ(stream.channels().size(), 3U);
}

INSTANTIATE_TEST_SUITE_P(AllCompressions, McapRoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd, Compression::kLz4),
                         [](const auto& param_info) {
                           return std::string(param_info.param == Compression::kNone ? "none"
                                              : param_info.param == Compression::kZstd ? "zstd"
                                                                                  : "lz4");
                         });

TEST_F(McapTest, EmptyRecordingIsValid) {
  const auto file = path("empty.mcap");
  { Writer writer(file, {}); }  // the destructor closes
  auto reader = IndexedReader::open(file);
  EXPECT_EQ(reader.summary().message_count, 0U);
  EXPECT_EQ(reader.summary().chunk_count, 0U);
  EXPECT_TRUE(reader.read_messages().empty());
  EXPECT_TRUE(stream_messages(file).empty());
}

TEST_F(McapTest, ManyChannels) {
  const auto file = path("many.mcap");
  WriterOptions options;
  options.chunk_size_bytes = 8192;
  std::vector<ChannelId> ids;
  {
    Writer writer(file, options);
    for (int i = 0; i < 500; ++i) ids.push_back(writer.add_channel(fmt::format("/topic/{}", i), "json", 0));
    for (int round = 0; round < 4; ++round) {
      for (std::size_t i = 0; i < ids.size(); ++i) {
        writer.write(ids[i], static_cast<Timestamp>(round * 1000 + static_cast<int>(i)), 0, 0, std::string_view("{}"));
      }
    }
    EXPECT_EQ(writer.close().message_count, 2000U);
  }
  auto reader = IndexedReader::open(file);
  ASSERT_EQ(reader.summary().channels.size(), 500U);
  for (const auto& [id, channel] : reader.summary().channels) EXPECT_EQ(channel.message_count, 4U) << id;
  MessageFilter filter;
  filter.topics = {"/topic/7", "/topic/499"};
  const auto messages = reader.read_messages(filter);
  ASSERT_EQ(messages.size(), 8U);
  for (const auto& message : messages) {
    EXPECT_TRUE(message.channel_id == ids[7] || message.channel_id == ids[499]);
  }
  EXPECT_EQ(stream_messages(file).size(), 2000U);
}

TEST_F(McapTest, IndexedReaderReturnsLogTimeOrderAcrossOverlappingChunks) {
  const auto file = path("order.mcap");
  WriterOptions options;
  options.chunk_size_bytes = 1024;
  options.max_chunk_duration_ns = 0;
  std::vector<Timestamp> times;
  std::mt19937 random(42);
  for (int i = 0; i < 2000; ++i) times.push_back(static_cast<Timestamp>(random() % 5000));
  {
    Writer writer(file, options);
    const auto channel = writer.add_channel("/t", "json", 0);
    for (std::size_t i = 0; i < times.size(); ++i) {
      writer.write(channel, times[i], 0, static_cast<std::uint32_t>(i), std::string_view("{}"));
    }
    writer.close();
  }
  auto reader = IndexedReader::open(file);
  ASSERT_GT(reader.summary().chunk_count, 10U);
  const auto messages = reader.read_messages();
  ASSERT_EQ(messages.size(), times.size());
  for (std::size_t i = 1; i < messages.size(); ++i) {
    ASSERT_LE(messages[i - 1].log_time, messages[i].log_time) << i;
    if (messages[i - 1].log_time == messages[i].log_time) {
      EXPECT_LT(messages[i - 1].sequence, messages[i].sequence) << "ties keep file order";
    }
  }
}

TEST_F(McapTest, TopicAndTimeRangeQueries) {
  const auto file = path("query.mcap");
  WriterOptions options;
  options.chunk_size_bytes = 2048;
  write_sample(file, 900, options);  // log times 1000 + i * 10 ms
  auto reader = IndexedReader::open(file);

  MessageFilter range;
  range.start_time = 1000 + 100 * 10'000'000ULL;
  range.end_time = 1000 + 199 * 10'000'000ULL;  // inclusive
  auto messages = reader.read_messages(range);
  ASSERT_EQ(messages.size(), 100U);
  EXPECT_EQ(messages.front().sequence, 100U);
  EXPECT_EQ(messages.back().sequence, 199U);

  MessageFilter topic_and_range = range;
  topic_and_range.topics = {"/b"};
  messages = reader.read_messages(topic_and_range);
  ASSERT_EQ(messages.size(), 34U);  // sequences 100, 103, ..., 199
  for (const auto& message : messages) EXPECT_EQ(reader.channel(message.channel_id).topic, "/b");

  MessageFilter unknown_topic;
  unknown_topic.topics = {"/nope"};
  EXPECT_TRUE(reader.read_messages(unknown_topic).empty());

  // The cursor is lazy: reading a few messages works without draining the query.
  auto cursor = reader.messages({});
  for (int i = 0; i < 3; ++i) EXPECT_EQ(cursor.next()->sequence, static_cast<std::uint32_t>(i));
}

TEST_F(McapTest, ChunksCloseAtMaxDurationAndFlush) {
  const auto file = path("duration.mcap");
  WriterOptions options;
  options.max_chunk_duration_ns = 1'000'000'000;
  Writer writer(file, options);
  const auto channel = writer.add_channel("/t", "json", 0);
  for (int i = 0; i < 95; ++i) {  // 100 ms apart: a chunk per second of log time
    writer.write(channel, static_cast<Timestamp>(i) * 100'000'000ULL, 0, 0, std::string_view("{}"));
  }
  // Before close, every closed chunk is already in the file and readable by streaming.
  StreamReaderOptions tolerant;
  tolerant.allow_truncation = true;
  const auto so_far = stream_messages(file, tolerant);
  EXPECT_EQ(so_far.size(), 90U);
  const auto summary = writer.close();
  EXPECT_EQ(summary.chunk_count, 10U);
  auto reader = IndexedReader::open(file);
  for (const auto& index : reader.summary().chunk_indexes) {
    EXPECT_LT(index.message_end_time - index.message_start_time, 1'000'000'000U);
  }
}

// ---- Corruption ----------------------------------------------------------------------------------

TEST_F(McapTest, ChunkCrcMismatchIsReportedWithOffset) {
  const auto file = path("crc.mcap");
  WriterOptions options;
  options.compression = Compression::kNone;
  options.chunk_size_bytes = 4096;
  write_sample(file, 300, options);
  const ChunkIndex second = IndexedReader::open(file).summary().chunk_indexes.at(1);

  ByteBuffer bytes = read_file(file);
  // Flip a byte near the end of the second chunk's records (inside a message payload).
  bytes.at(second.chunk_start_offset + second.chunk_length - 3) ^= std::byte{0x01};
  const auto broken = path("crc_broken.mcap");
  write_file(broken, bytes);

  auto reader = IndexedReader::open(broken);  // the index itself is intact
  const std::string error = error_of([&] { (void)reader.read_messages(); });
  EXPECT_NE(error.find("CRC mismatch"), std::string::npos) << error;
  EXPECT_NE(error.find(fmt::format("byte offset {}", second.chunk_start_offset)), std::string::npos) << error;
  EXPECT_NE(error.find(broken.string()), std::string::npos) << error;

  const std::string stream_error = error_of([&] { (void)stream_messages(broken); });
  EXPECT_NE(stream_error.find("CRC mismatch"), std::string::npos) << stream_error;

  ReaderOptions no_crc;
  no_crc.validate_crcs = false;
  EXPECT_EQ(IndexedReader::open(broken, no_crc).read_messages().size(), 300U);

  StreamReaderOptions skip;
  skip.skip_corrupt_chunks = true;
  auto stream = StreamReader::open(broken, skip);
  std::uint64_t count = 0;
  while (stream.next_message()) ++count;
  EXPECT_LT(count, 300U);
  EXPECT_EQ(stream.status().corrupt_chunks_skipped, 1U);
  EXPECT_EQ(stream.status().bytes_skipped, second.chunk_length);
}

TEST_F(McapTest, SummaryAndDataSectionAndAttachmentCrcsAreChecked) {
  const auto file = path("crcs.mcap");
  write_sample(file, 50, {});
  auto reader = IndexedReader::open(file);
  const std::uint64_t attachment_offset = reader.summary().attachments.at(0).offset;
  const std::uint64_t first_message_index = reader.summary().chunk_indexes.at(0).chunk_start_offset +
                                            reader.summary().chunk_indexes.at(0).chunk_length;
  const ByteBuffer original = read_file(file);

  // A byte in the summary section (the last SummaryOffset record's group length).
  ByteBuffer bytes = original;
  bytes.at(bytes.size() - 8 - detail::kFooterRecordLength - 1) ^= std::byte{0x40};
  write_file(path("summary.mcap"), bytes);
  std::string error = error_of([&] { (void)IndexedReader::open(path("summary.mcap")); });
  EXPECT_NE(error.find("summary CRC mismatch"), std::string::npos) << error;

  // A byte in the message index after the first chunk: only the data section CRC covers it.
  bytes = original;
  bytes.at(first_message_index + detail::kRecordPrefixLength) ^= std::byte{0x10};  // its channel id
  write_file(path("data.mcap"), bytes);
  error = error_of([&] { (void)stream_messages(path("data.mcap")); });
  EXPECT_NE(error.find("data section CRC mismatch"), std::string::npos) << error;

  // A byte of the attachment data ("hello").
  bytes = original;
  const auto hello = std::search(bytes.begin() + static_cast<std::ptrdiff_t>(attachment_offset), bytes.end(),
                                 reinterpret_cast<const std::byte*>("hello"),
                                 reinterpret_cast<const std::byte*>("hello") + 5);
  ASSERT_NE(hello, bytes.end());
  *hello = std::byte{'j'};
  write_file(path("attachment.mcap"), bytes);
  auto damaged = IndexedReader::open(path("attachment.mcap"));
  error = error_of([&] { (void)damaged.read_attachment(damaged.summary().attachments.at(0)); });
  EXPECT_NE(error.find("Attachment 'notes.txt': CRC mismatch"), std::string::npos) << error;
}

TEST_F(McapTest, EmptyFileBadMagicAndMissingFileAreInputErrors) {
  write_file(path("empty.mcap"), {});
  std::string error = error_of([&] { (void)IndexedReader::open(path("empty.mcap")); });
  EXPECT_NE(error.find("empty"), std::string::npos) << error;
  EXPECT_NE(error.find(path("empty.mcap").string()), std::string::npos) << error;
  error = error_of([&] { (void)StreamReader::open(path("empty.mcap")); });
  EXPECT_NE(error.find("empty"), std::string::npos) << error;

  const std::string text = "this is not an mcap file, just some text that is long enough";
  write_file(path("text.mcap"), std::as_bytes(std::span<const char>(text.data(), text.size())));
  error = error_of([&] { (void)IndexedReader::open(path("text.mcap")); });
  EXPECT_NE(error.find("bad magic"), std::string::npos) << error;
  EXPECT_NE(error.find("byte offset 0"), std::string::npos) << error;
  error = error_of([&] { (void)StreamReader::open(path("text.mcap")); });
  EXPECT_NE(error.find("bad magic"), std::string::npos) << error;

  error = error_of([&] { (void)IndexedReader::open(path("missing.mcap")); });
  EXPECT_NE(error.find("does not exist"), std::string::npos) << error;
}

/// magic + Header, as the start of hand-made files.
ByteBuffer file_start() {
  ByteBuffer out(kMagic.begin(), kMagic.end());
  detail::append_record(out, Header{"", "test"});
  return out;
}

void append_raw_record(ByteBuffer& out, std::uint8_t opcode, std::uint64_t length, std::span<const std::byte> content) {
  detail::ByteWriter w(out);
  w.u8(opcode);
  w.u64(length);
  w.bytes(content);
}

TEST_F(McapTest, UnknownOpcodesAreSkipped) {
  const std::string junk = "future record content";
  const auto junk_bytes = std::as_bytes(std::span<const char>(junk.data(), junk.size()));
  Channel channel;
  channel.id = 1;
  channel.topic = "/t";
  channel.message_encoding = "json";

  // Chunk records: unknown record, channel, unknown record, message.
  ByteBuffer chunk_records;
  append_raw_record(chunk_records, 0x81, junk.size(), junk_bytes);
  detail::append_record(chunk_records, channel);
  append_raw_record(chunk_records, 0x7F, junk.size(), junk_bytes);
  const std::uint64_t message_offset = chunk_records.size();
  detail::append_message(chunk_records, 1, 7, 100, 100, std::as_bytes(std::span<const char>("{}", 2)));

  ByteBuffer bytes = file_start();
  append_raw_record(bytes, 0x80, junk.size(), junk_bytes);  // in the data section
  const std::uint64_t chunk_offset = bytes.size();
  Chunk header;
  header.message_start_time = 100;
  header.message_end_time = 100;
  header.uncompressed_size = chunk_records.size();
  header.uncompressed_crc = detail::crc32(chunk_records);
  detail::append_chunk(bytes, header, chunk_records);
  const std::uint64_t chunk_length = bytes.size() - chunk_offset;
  const std::uint64_t message_index_offset = bytes.size();
  detail::append_record(bytes, MessageIndex{1, {{100, message_offset}}});
  const std::uint64_t message_index_length = bytes.size() - message_index_offset;
  detail::append_record(bytes, DataEnd{0});
  const std::uint64_t summary_start = bytes.size();
  detail::append_record(bytes, channel);
  append_raw_record(bytes, 0x90, junk.size(), junk_bytes);  // in the summary section
  ChunkIndex index;
  index.message_start_time = 100;
  index.message_end_time = 100;
  index.chunk_start_offset = chunk_offset;
  index.chunk_length = chunk_length;
  index.message_index_offsets = {{1, message_index_offset}};
  index.message_index_length = message_index_length;
  index.compressed_size = chunk_records.size();
  index.uncompressed_size = chunk_records.size();
  detail::append_record(bytes, index);
  detail::append_record(bytes, Footer{summary_start, 0, 0});
  bytes.insert(bytes.end(), kMagic.begin(), kMagic.end());
  const auto file = path("unknown.mcap");
  write_file(file, bytes);

  auto stream = StreamReader::open(file);
  int unknown = 0;
  int messages = 0;
  while (auto record = stream.next_record()) {
    unknown += std::holds_alternative<UnknownRecord>(record->record) ? 1 : 0;
    messages += std::holds_alternative<Message>(record->record) ? 1 : 0;
  }
  EXPECT_EQ(unknown, 2);  // data and summary section; the ones inside the chunk are dropped silently
  EXPECT_EQ(messages, 1);
  EXPECT_TRUE(stream.status().complete);

  auto reader = IndexedReader::open(file);
  const auto read = reader.read_messages();
  ASSERT_EQ(read.size(), 1U);
  EXPECT_EQ(read[0].sequence, 7U);
  EXPECT_EQ(reader.summary().message_count, 1U);  // no Statistics record: counted from the chunks
}

TEST_F(McapTest, ImpossibleLengthsAreRejectedWithoutAllocating) {
  // A record claiming 2^62 bytes of content.
  ByteBuffer bytes = file_start();
  const std::uint64_t record_offset = bytes.size();
  append_raw_record(bytes, static_cast<std::uint8_t>(Opcode::kChunk), std::uint64_t{1} << 62, {});
  bytes.resize(bytes.size() + 64);
  std::string error = error_of([&] { (void)StreamReader::from_memory(bytes, "huge.mcap").next_record(); });
  EXPECT_NE(error.find("extends past the end of the file"), std::string::npos) << error;
  EXPECT_NE(error.find(fmt::format("byte offset {}", record_offset)), std::string::npos) << error;
  EXPECT_NE(error.find("huge.mcap"), std::string::npos) << error;

  // A Schema whose name claims 4 GB inside a 20-byte record.
  bytes = file_start();
  {
    ByteBuffer content;
    detail::ByteWriter w(content);
    w.u16(1);
    w.u32(0xFFFFFFF0U);
    w.bytes(std::as_bytes(std::span<const char>("abcdefghijklmn", 14)));
    append_raw_record(bytes, static_cast<std::uint8_t>(Opcode::kSchema), content.size(), content);
  }
  error = error_of([&] { (void)StreamReader::from_memory(bytes, "schema.mcap").next_record(); });
  EXPECT_NE(error.find("Schema record: field 'name' needs 4294967280 bytes"), std::string::npos) << error;

  // A chunk that claims to decompress to 1 TiB.
  bytes = file_start();
  const std::uint64_t chunk_offset = bytes.size();
  Chunk header;
  header.uncompressed_size = std::uint64_t{1} << 40;
  header.compression = "zstd";
  const ByteBuffer some(16, std::byte{0});
  detail::append_chunk(bytes, header, some);
  error = error_of([&] { (void)StreamReader::from_memory(bytes, "bomb.mcap").next_record(); });
  EXPECT_NE(error.find("exceeds the reader's limit"), std::string::npos) << error;
  EXPECT_NE(error.find(fmt::format("byte offset {}", chunk_offset)), std::string::npos) << error;

  // Chunks whose records are larger than their stated uncompressed size.
  for (const Compression compression : {Compression::kNone, Compression::kZstd, Compression::kLz4}) {
    ByteBuffer records;
    Channel channel;
    channel.id = 1;
    channel.topic = std::string(200, 't');
    detail::append_record(records, channel);
    Chunk lying;
    lying.uncompressed_size = records.size() / 2;
    lying.compression = std::string(compression_name(compression));
    bytes = file_start();
    detail::append_chunk(bytes, lying, detail::compress(compression, 0, records));
    error = error_of([&] { (void)StreamReader::from_memory(bytes, "lying.mcap").next_record(); });
    EXPECT_NE(error.find("states uncompressed size"), std::string::npos) << error;
  }

  // A chunk index pointing past the data section.
  const auto file = path("index.mcap");
  write_sample(file, 10, {});
  bytes = read_file(file);
  auto reader = IndexedReader::open(file);
  const auto& first = reader.summary().chunk_indexes.at(0);
  // Find the ChunkIndex record's chunk_length field by its value and make it enormous.
  ByteBuffer needle;
  detail::ByteWriter(needle).u64(first.chunk_start_offset);
  detail::ByteWriter(needle).u64(first.chunk_length);
  const auto at = std::search(bytes.begin() + static_cast<std::ptrdiff_t>(first.chunk_start_offset + first.chunk_length),
                              bytes.end(), needle.begin(), needle.end());
  ASSERT_NE(at, bytes.end());
  for (int i = 8; i < 16; ++i) at[i] = std::byte{0x7F};
  error = error_of([&] {
    ReaderOptions no_crc;
    no_crc.validate_crcs = false;  // get past the summary CRC to the bounds check
    (void)IndexedReader::from_memory(bytes, "index.mcap", no_crc);
  });
  EXPECT_NE(error.find("lies outside the data section"), std::string::npos) << error;
}

// ---- Truncation and recovery ---------------------------------------------------------------------

TEST_F(McapTest, TruncatedFileIsStreamedAndRecovered) {
  const auto file = path("full.mcap");
  WriterOptions options;
  options.chunk_size_bytes = 2048;
  write_sample(file, 1000, options);
  const ByteBuffer full = read_file(file);

  auto index = IndexedReader::open(file);
  const auto& chunks = index.summary().chunk_indexes;
  ASSERT_GT(chunks.size(), 10U);
  // Cut in the middle of the 6th chunk: 5 complete chunks (plus their message indexes) survive.
  const ChunkIndex& cut_chunk = chunks.at(5);
  const std::uint64_t cut = cut_chunk.chunk_start_offset + cut_chunk.chunk_length / 2;
  const auto truncated = path("truncated.mcap");
  write_file(truncated, std::span<const std::byte>(full).first(cut));
  std::uint64_t expected = 0;
  for (std::size_t i = 0; i < 5; ++i) {
    auto in_chunk = index.read_messages({{}, chunks[i].message_start_time, chunks[i].message_end_time});
    expected += in_chunk.size();
  }

  std::string error = error_of([&] { (void)IndexedReader::open(truncated); });
  EXPECT_NE(error.find("no closing magic"), std::string::npos) << error;
  EXPECT_NE(error.find("recover()"), std::string::npos) << error;

  error = error_of([&] { (void)stream_messages(truncated); });
  EXPECT_NE(error.find("extends past the end of the file"), std::string::npos) << error;
  EXPECT_NE(error.find(fmt::format("byte offset {}", cut_chunk.chunk_start_offset)), std::string::npos) << error;

  StreamReaderOptions tolerant;
  tolerant.allow_truncation = true;
  auto stream = StreamReader::open(truncated, tolerant);
  std::uint64_t streamed = 0;
  while (stream.next_message()) ++streamed;
  EXPECT_EQ(streamed, expected);
  EXPECT_TRUE(stream.status().truncated);
  EXPECT_FALSE(stream.status().complete);
  EXPECT_EQ(stream.status().valid_end_offset, cut_chunk.chunk_start_offset);

  const FileSummary summary = read_summary(truncated);
  EXPECT_FALSE(summary.from_index);
  EXPECT_TRUE(summary.truncated);
  EXPECT_EQ(summary.message_count, expected);
  EXPECT_EQ(summary.chunk_count, 5U);
  EXPECT_EQ(summary.metadata.size(), 1U);

  const auto recovered = path("recovered.mcap");
  const RecoverySummary result = recover(truncated, recovered);
  EXPECT_EQ(result.messages_kept, expected);
  EXPECT_EQ(result.chunks_kept, 5U);
  EXPECT_EQ(result.metadata_kept, 1U);
  EXPECT_EQ(result.attachments_kept, 1U);
  EXPECT_EQ(result.bytes_dropped, cut - cut_chunk.chunk_start_offset);
  EXPECT_FALSE(result.input_was_complete);
  EXPECT_FALSE(result.stop_reason.empty());

  auto reader = IndexedReader::open(recovered);
  EXPECT_EQ(reader.summary().message_count, expected);
  const auto messages = reader.read_messages();
  ASSERT_EQ(messages.size(), expected);
  for (std::uint64_t i = 0; i < messages.size(); ++i) EXPECT_EQ(messages[i].data_as_string(), payload_for(i));
  EXPECT_EQ(reader.summary().channels.at(1).channel.metadata.at("frame"), "world");
  EXPECT_TRUE(stream_messages(recovered).size() == expected);

  EXPECT_NE(error_of([&] { (void)recover(truncated, truncated); }).find("over its input"), std::string::npos);
}

TEST_F(McapTest, RecoveryKeepsChannelsThatHadNoMessageYet) {
  // A recording cut after its first chunk: channel /late (and its schema) has no message in it.
  const auto file = path("cut.mcap");
  std::uint64_t first_chunk_end = 0;
  {
    WriterOptions options;
    options.chunk_size_bytes = 1U << 20;
    Writer writer(file, options);
    const auto pose = writer.add_schema("vtb.Pose", "jsonschema", std::string_view(R"({"type":"object"})"));
    const auto late_schema = writer.add_schema("vtb.Late", "jsonschema", std::string_view(R"({"title":"late"})"));
    const ChannelId early = writer.add_channel("/early", "json", pose);
    const ChannelId late = writer.add_channel("/late", "json", late_schema, {{"vtb.role", "ground_truth"}});
    for (std::uint32_t i = 0; i < 20; ++i) writer.write(early, i, i, i, payload_for(i));
    writer.flush();
    first_chunk_end = fs::file_size(file);
    writer.write(late, 100, 100, 0, payload_for(1));
    writer.close();
  }
  const ByteBuffer full = read_file(file);
  const auto truncated = path("truncated.mcap");
  write_file(truncated, std::span<const std::byte>(full).first(first_chunk_end + 5));
  const FileSummary summary = read_summary(truncated);
  ASSERT_TRUE(summary.truncated);
  EXPECT_EQ(summary.message_count, 20U);
  ASSERT_EQ(summary.channels.size(), 2U) << "the stream lists the channel without messages";

  const auto recovered = path("recovered.mcap");
  const RecoverySummary result = recover(truncated, recovered);
  EXPECT_EQ(result.messages_kept, 20U);
  auto reader = IndexedReader::open(recovered);
  std::map<std::string, const ChannelSummary*> by_topic;
  for (const auto& [id, c] : reader.summary().channels) by_topic[c.channel.topic] = &c;
  ASSERT_EQ(by_topic.size(), 2U);
  ASSERT_TRUE(by_topic.count("/late"));
  EXPECT_EQ(by_topic.at("/late")->message_count, 0U);
  EXPECT_EQ(by_topic.at("/late")->schema_name, "vtb.Late");
  EXPECT_EQ(by_topic.at("/late")->channel.metadata.at("vtb.role"), "ground_truth");
  EXPECT_EQ(by_topic.at("/early")->message_count, 20U);
}

TEST(McapCrc, EqualsZlibForEveryLengthAndAlignment) {
  std::vector<std::byte> bytes(4096 + 16);
  std::uint32_t x = 12345;
  for (auto& b : bytes) b = static_cast<std::byte>((x = x * 1103515245U + 12345U) >> 24);
  for (std::size_t length = 0; length <= 3000; ++length) {
    for (const std::size_t offset : {0, 1, 7, 13}) {
      for (const std::uint32_t initial : {0U, 0xDEADBEEFU}) {
        const auto part = std::span<const std::byte>(bytes).subspan(offset, length);
        const auto expected = static_cast<std::uint32_t>(
            ::crc32_z(initial, reinterpret_cast<const Bytef*>(part.data()), part.size()));
        ASSERT_EQ(detail::crc32_update(initial, part), expected) << "length " << length << " offset " << offset;
      }
    }
  }
  EXPECT_EQ(detail::crc32(std::as_bytes(std::span<const char>("123456789", 9))), 0xCBF43926U);  // the check value
}

TEST_F(McapTest, Lz4AccelerationAndHighCompressionLevelsRoundTrip) {
  std::uint64_t previous_stored = 0;
  for (const int level : {9, 0, -4, -32}) {  // LZ4-HC, default, faster, fastest
    const auto file = path(fmt::format("lz4_{}.mcap", level));
    WriterOptions options;
    options.compression = Compression::kLz4;
    options.compression_level = level;
    const WriterSummary written = write_sample(file, 300, options);
    EXPECT_LT(written.compressed_chunk_bytes, written.uncompressed_chunk_bytes) << level;
    EXPECT_GE(written.compressed_chunk_bytes, previous_stored) << "faster levels are not more compact";
    previous_stored = written.compressed_chunk_bytes;
    const auto messages = IndexedReader::open(file).read_messages();
    ASSERT_EQ(messages.size(), 300U);
    for (std::uint64_t i = 0; i < messages.size(); ++i) EXPECT_EQ(messages[i].data_as_string(), payload_for(i));
  }
}

TEST_F(McapTest, EveryTruncationPointIsHandled) {
  const auto file = path("small.mcap");
  WriterOptions options;
  options.chunk_size_bytes = 1024;
  options.compression = Compression::kLz4;
  write_sample(file, 60, options);
  const ByteBuffer full = read_file(file);
  StreamReaderOptions tolerant;
  tolerant.allow_truncation = true;
  std::uint64_t previous = 0;
  for (std::size_t length = 0; length < full.size(); length += 7) {
    const auto part = std::span<const std::byte>(full).first(length);
    if (length < kMagic.size() + detail::kRecordPrefixLength + 12) {  // no complete header
      EXPECT_THROW((void)StreamReader::from_memory(part, "part", tolerant), InputError) << length;
      continue;
    }
    auto stream = StreamReader::from_memory(part, "part", tolerant);
    std::uint64_t count = 0;
    while (stream.next_message()) ++count;
    EXPECT_GE(count, previous) << "a longer prefix never yields fewer messages";
    previous = count;
    EXPECT_THROW((void)IndexedReader::from_memory(part, "part"), InputError) << length;
  }
  EXPECT_EQ(previous, 60U);
}

TEST_F(McapTest, RecordingKilledWithSigkillIsRecovered) {
  const auto file = path("killed.mcap");
  constexpr int kMessages = 5000;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    WriterOptions options;
    options.chunk_size_bytes = 4096;
    Writer writer(file, options);
    const auto channel = writer.add_channel("/pose", "json", 0);
    for (int i = 0; i < kMessages; ++i) {
      writer.write(channel, static_cast<Timestamp>(i) * 1'000'000ULL, 0, static_cast<std::uint32_t>(i),
                   payload_for(static_cast<std::uint64_t>(i)));
    }
    ::kill(::getpid(), SIGKILL);  // no close(), no destructors, no stdio flush
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  ASSERT_EQ(WTERMSIG(status), SIGKILL);

  const auto recovered = path("recovered.mcap");
  const RecoverySummary result = recover(file, recovered);
  EXPECT_FALSE(result.input_was_complete);
  EXPECT_GT(result.chunks_kept, 0U);
  EXPECT_GT(result.messages_kept, kMessages / 2);  // only the open chunk is lost
  EXPECT_LT(result.messages_kept, static_cast<std::uint64_t>(kMessages));
  auto reader = IndexedReader::open(recovered);
  const auto messages = reader.read_messages();
  ASSERT_EQ(messages.size(), result.messages_kept);
  for (std::size_t i = 0; i < messages.size(); ++i) EXPECT_EQ(messages[i].sequence, i);
}

TEST_F(McapTest, RecoverDropsCorruptChunksAndKeepsTheRest) {
  const auto file = path("corrupt.mcap");
  WriterOptions options;
  options.compression = Compression::kZstd;
  options.chunk_size_bytes = 2048;
  write_sample(file, 500, options);
  auto index = IndexedReader::open(file);
  const ChunkIndex third = index.summary().chunk_indexes.at(2);
  const std::uint64_t third_count =
      index.read_messages({{}, third.message_start_time, third.message_end_time}).size();
  ByteBuffer bytes = read_file(file);
  bytes.at(third.chunk_start_offset + third.chunk_length - 10) ^= std::byte{0xFF};  // inside the zstd frame
  const auto broken = path("broken.mcap");
  write_file(broken, bytes);

  const RecoverySummary result = recover(broken, path("fixed.mcap"));
  EXPECT_EQ(result.chunks_dropped, 1U);
  EXPECT_EQ(result.messages_kept, 500U - third_count);
  EXPECT_EQ(result.bytes_dropped, third.chunk_length);
  EXPECT_TRUE(result.input_was_complete);
  EXPECT_EQ(IndexedReader::open(path("fixed.mcap")).summary().message_count, 500U - third_count);
}

// ---- Damage in the middle: resynchronising on the next valid record ------------------------------

/// Messages per chunk of an intact file (log times increase, so chunk time ranges are disjoint).
std::vector<std::uint64_t> messages_per_chunk(IndexedReader& reader) {
  std::vector<std::uint64_t> counts;
  for (const auto& chunk : reader.summary().chunk_indexes) {
    counts.push_back(reader.read_messages({{}, chunk.message_start_time, chunk.message_end_time}).size());
  }
  return counts;
}

/// Messages in the chunks that hold at least one of `damaged` (byte offsets).
std::uint64_t messages_in_damaged_chunks(IndexedReader& reader, const std::vector<std::uint64_t>& damaged) {
  const auto counts = messages_per_chunk(reader);
  const auto& chunks = reader.summary().chunk_indexes;
  std::uint64_t lost = 0;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    const std::uint64_t begin = chunks[i].chunk_start_offset;
    const std::uint64_t end = begin + chunks[i].chunk_length;
    if (std::any_of(damaged.begin(), damaged.end(), [&](std::uint64_t at) { return at >= begin && at < end; })) {
      lost += counts[i];
    }
  }
  return lost;
}

/// Every message of `file` is one that write_sample wrote (payload matches its sequence), once.
void expect_only_intact_messages(const fs::path& file, std::uint64_t written) {
  auto reader = IndexedReader::open(file);
  std::set<std::uint32_t> seen;
  for (const auto& message : reader.read_messages()) {
    ASSERT_LT(message.sequence, written);
    EXPECT_EQ(message.data_as_string(), payload_for(message.sequence));
    EXPECT_TRUE(seen.insert(message.sequence).second) << "message " << message.sequence << " twice";
  }
}

constexpr std::uint64_t kDamageMessages = 30000;

WriterSummary write_damage_sample(const fs::path& file) {
  WriterOptions options;
  options.compression = Compression::kZstd;
  options.chunk_size_bytes = 8192;
  return write_sample(file, kDamageMessages, options);
}

TEST_F(McapTest, RecoverSkipsAZeroedBlockAndKeepsEveryChunkAfterIt) {
  const auto file = path("intact.mcap");
  write_damage_sample(file);
  ByteBuffer bytes = read_file(file);
  auto intact = IndexedReader::open(file);
  ASSERT_GT(intact.summary().chunk_indexes.size(), 100U);
  const std::uint64_t block = bytes.size() / 2;
  std::vector<std::uint64_t> damaged;
  for (std::uint64_t i = block; i < block + 4096; ++i) {
    bytes.at(i) = std::byte{0};
    damaged.push_back(i);
  }
  const std::uint64_t lost = messages_in_damaged_chunks(intact, damaged);
  ASSERT_GT(lost, 0U);
  const auto broken = path("zeroed.mcap");
  write_file(broken, bytes);

  const auto fixed = path("fixed.mcap");
  const RecoverySummary result = recover(broken, fixed);
  EXPECT_EQ(result.messages_kept, kDamageMessages - lost) << "only the chunks the block touches are lost";
  EXPECT_TRUE(result.input_was_complete);
  EXPECT_TRUE(result.input_was_corrupt);
  EXPECT_FALSE(result.input_was_truncated);
  EXPECT_GE(result.damaged_ranges, 1U);
  ASSERT_FALSE(result.damage.empty());
  EXPECT_LE(result.damage.front().offset, block + 4096);
  EXPECT_GE(result.bytes_dropped, 4096U);
  EXPECT_TRUE(result.messages_lost_exact);
  EXPECT_EQ(result.messages_lost, lost);
  ASSERT_TRUE(result.input_message_count.has_value());
  EXPECT_EQ(*result.input_message_count, kDamageMessages);
  EXPECT_EQ(IndexedReader::open(fixed).summary().message_count, kDamageMessages - lost);
  expect_only_intact_messages(fixed, kDamageMessages);

  // The stream reader goes on after the block too.
  StreamReaderOptions resync;
  resync.allow_truncation = true;
  resync.resync = true;
  EXPECT_EQ(stream_messages(broken, resync).size(), kDamageMessages - lost);
}

TEST_F(McapTest, RecoverAfterRandomBitFlipsKeepsEveryChunkTheyMissed) {
  const auto file = path("intact.mcap");
  write_damage_sample(file);
  ByteBuffer bytes = read_file(file);
  auto intact = IndexedReader::open(file);
  std::mt19937_64 random(20);  // fixed seed: the same 100 flips every run
  std::uniform_int_distribution<std::uint64_t> bit(0, bytes.size() * 8 - 1);
  std::vector<std::uint64_t> damaged;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t b = bit(random);
    bytes.at(b / 8) ^= static_cast<std::byte>(1U << (b % 8));
    damaged.push_back(b / 8);
  }
  const std::uint64_t at_most_lost = messages_in_damaged_chunks(intact, damaged);
  const auto broken = path("flipped.mcap");
  write_file(broken, bytes);

  const auto fixed = path("fixed.mcap");
  const RecoverySummary result = recover(broken, fixed);
  // A flip in a chunk field outside its CRC (a time range) may leave the chunk readable.
  EXPECT_GE(result.messages_kept, kDamageMessages - at_most_lost);
  EXPECT_LT(result.messages_kept, kDamageMessages);
  EXPECT_TRUE(result.input_was_corrupt);
  EXPECT_GT(result.chunks_dropped, 0U);
  expect_only_intact_messages(fixed, kDamageMessages);
}

TEST_F(McapTest, RecoverRefusesAnInputWithNothingLeftAndWritesNothing) {
  const auto file = path("intact.mcap");
  write_damage_sample(file);
  ByteBuffer bytes = read_file(file);
  // Everything from the first chunk on zeroed.
  const std::uint64_t header_end = IndexedReader::open(file).summary().chunk_indexes.front().chunk_start_offset;
  std::fill(bytes.begin() + static_cast<std::ptrdiff_t>(header_end), bytes.end(), std::byte{0});
  const auto broken = path("zeroed.mcap");
  write_file(broken, bytes);
  const auto fixed = path("fixed.mcap");
  const std::string error = error_of([&] { (void)recover(broken, fixed); });
  EXPECT_NE(error.find("no message could be recovered"), std::string::npos) << error;
  EXPECT_NE(error.find(broken.string()), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(fixed)) << "nothing is written";
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find("partial"), std::string::npos) << entry.path();
  }
}

TEST_F(McapTest, ReadSummaryTellsTruncationFromCorruptionAndABadSummary) {
  const auto file = path("intact.mcap");
  WriterOptions options;
  options.compression = Compression::kZstd;
  options.chunk_size_bytes = 2048;
  write_sample(file, 500, options);
  const ByteBuffer full = read_file(file);
  auto intact = IndexedReader::open(file);
  const auto& chunks = intact.summary().chunk_indexes;
  ASSERT_GT(chunks.size(), 4U);
  const std::uint64_t summary_start = [&] {
    auto stream = StreamReader::open(file);
    while (auto record = stream.next_record()) {
      if (const auto* footer = std::get_if<Footer>(&record->record)) return footer->summary_start;
    }
    return std::uint64_t{0};
  }();
  ASSERT_GT(summary_start, 0U);

  // Cut short: truncated, not corrupt.
  const auto cut = path("cut.mcap");
  write_file(cut, std::span<const std::byte>(full).first(chunks[3].chunk_start_offset + 20));
  FileSummary s = read_summary(cut);
  EXPECT_TRUE(s.truncated);
  EXPECT_FALSE(s.corrupt);
  EXPECT_TRUE(s.index_problem.empty()) << "an unfinished file has no summary to be damaged";

  // A flipped bit in the summary section: the data is whole, the index is not.
  ByteBuffer bad_summary = full;
  bad_summary.at(summary_start + 16) ^= std::byte{0x10};  // a letter of the first Schema name
  const auto summary_file = path("bad_summary.mcap");
  write_file(summary_file, bad_summary);
  s = read_summary(summary_file);
  EXPECT_FALSE(s.from_index);
  EXPECT_FALSE(s.truncated);
  EXPECT_FALSE(s.corrupt);
  EXPECT_NE(s.index_problem.find("CRC mismatch"), std::string::npos) << s.index_problem;
  EXPECT_EQ(s.message_count, 500U);

  // And a flipped bit inside the second chunk's records: corrupt at that chunk, not truncated.
  ByteBuffer bad_chunk = bad_summary;
  bad_chunk.at(chunks[1].chunk_start_offset + chunks[1].chunk_length - 10) ^= std::byte{0x01};
  // And a zeroed prefix of the fourth chunk: bytes that are no record, at that offset.
  std::fill_n(bad_chunk.begin() + static_cast<std::ptrdiff_t>(chunks[3].chunk_start_offset), 9, std::byte{0});
  const auto chunk_file = path("bad_chunk.mcap");
  write_file(chunk_file, bad_chunk);
  s = read_summary(chunk_file);
  EXPECT_FALSE(s.truncated);
  EXPECT_TRUE(s.corrupt);
  ASSERT_EQ(s.damage.size(), 2U);
  EXPECT_TRUE(s.damage[0].chunk);
  EXPECT_EQ(s.damage[0].offset, chunks[1].chunk_start_offset);
  EXPECT_NE(s.damage[0].reason.find("Chunk"), std::string::npos) << s.damage[0].reason;
  EXPECT_FALSE(s.damage[1].chunk);
  EXPECT_EQ(s.damage[1].offset, chunks[3].chunk_start_offset);
  EXPECT_NE(s.damage[1].reason.find("opcode 0x00"), std::string::npos) << s.damage[1].reason;
  EXPECT_LT(s.message_count, 500U);
  EXPECT_GT(s.message_count, 300U) << "the chunks after the damage are counted";
}

// ---- Options -------------------------------------------------------------------------------------

TEST(McapOptions, ValidateRejectsBadValues) {
  WriterOptions options;
  EXPECT_NO_THROW(options.validate());
  options.chunk_size_bytes = 0;
  EXPECT_THROW(options.validate(), InputError);
  options = {};
  options.compression = Compression::kLz4;
  options.compression_level = 99;
  EXPECT_THROW(options.validate(), InputError);
  options.compression_level = -kMaxLz4Acceleration - 1;
  EXPECT_THROW(options.validate(), InputError);
  options.compression_level = -kMaxLz4Acceleration;
  EXPECT_NO_THROW(options.validate());
  options = {};
  options.compression_level = 1000;
  EXPECT_THROW(options.validate(), InputError);
  ReaderOptions reader;
  reader.max_record_bytes = 10;
  EXPECT_THROW(reader.validate(), InputError);
}

TEST_F(McapTest, WriterRejectsUnknownIds) {
  Writer writer(path("ids.mcap"), {});
  EXPECT_THROW(writer.add_channel("/t", "json", 3), InputError);
  EXPECT_THROW(writer.write(1, 0, 0, 0, std::string_view("{}")), InputError);
  const auto channel = writer.add_channel("/t", "json", 0);
  EXPECT_NO_THROW(writer.write(channel, 0, 0, 0, std::string_view("{}")));
  writer.close();
  EXPECT_THROW(writer.write(channel, 0, 0, 0, std::string_view("{}")), RuntimeError);
}

}  // namespace
}  // namespace vtb::mcap
