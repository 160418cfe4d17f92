#include <map>
#include <system_error>

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/mcap/reader.hpp"
#include "vtb/mcap/writer.hpp"

namespace vtb::mcap {

namespace {

/// The message count of the input's Statistics record, if its summary section reads.
std::optional<std::uint64_t> indexed_message_count(const std::filesystem::path& path) {
  try {
    return IndexedReader::open(path).summary().message_count;
  } catch (const InputError&) {
    return std::nullopt;  // unfinished, or the summary is damaged too
  }
}

}  // namespace

RecoverySummary recover(const std::filesystem::path& in_path, const std::filesystem::path& out_path,
                        const RecoveryOptions& options) {
  const CommandInputs inputs;  // this recovery's inputs, none of an earlier command's
  std::error_code error;
  if (std::filesystem::equivalent(in_path, out_path, error)) {
    throw InputError("recover() cannot write its output over its input", SourceLocation{out_path.string(), 0, 0},
                     "choose another output path");
  }
  StreamReaderOptions read_options;
  read_options.allow_truncation = true;
  read_options.skip_corrupt_chunks = true;
  read_options.resync = true;
  auto reader = StreamReader::open(in_path, read_options);  // notes the input

  WriterOptions write_options = options.writer;
  if (write_options.profile.empty()) write_options.profile = reader.header().profile;
  OutputFile out(out_path, "recovered recording");
  Writer writer(out.temp_path(), write_options);

  RecoverySummary summary;
  std::map<SchemaId, SchemaId> schema_ids;    // input id -> output id
  std::map<ChannelId, ChannelId> channel_ids;  // input id -> output id
  while (auto record = reader.next_record()) {
    // Records after a DataEnd are not skipped: the summary section holds no Message, Chunk,
    // Metadata or Attachment record (so nothing is counted twice, and its Schemas and Channels
    // are those of the data section), and a damaged record may read as a DataEnd.
    if (const auto* schema = std::get_if<Schema>(&record->record)) {
      if (schema->id != 0 && !schema_ids.contains(schema->id)) {
        schema_ids[schema->id] = writer.add_schema(schema->name, schema->encoding, schema->data);
      }
    } else if (const auto* channel = std::get_if<Channel>(&record->record)) {
      // The stream reader has checked that schemas precede their channels and channels their messages.
      const auto mapped_schema = schema_ids.find(channel->schema_id);
      if (!channel_ids.contains(channel->id)) {
        channel_ids[channel->id] = writer.add_channel(
            channel->topic, channel->message_encoding,
            mapped_schema != schema_ids.end() ? mapped_schema->second : SchemaId{0},
                                                      channel->metadata);
      }
    } else if (const auto* message = std::get_if<Message>(&record->record)) {
      const auto mapped_channel = channel_ids.find(message->channel_id);
      if (mapped_channel != channel_ids.end()) {
        writer.write(mapped_channel->second, message->log_time, message->publish_time, message->sequence, message->data);
        summary.messages_kept += 1;
      }
    } else if (std::holds_alternative<Chunk>(record->record)) {
      summary.chunks_kept += 1;
    } else if (const auto* metadata = std::get_if<Metadata>(&record->record)) {
      writer.write_metadata(metadata->name, metadata->metadata);
      summary.metadata_kept += 1;
    } else if (const auto* attachment = std::get_if<Attachment>(&record->record)) {
      writer.write_attachment(attachment->name, attachment->media_type, attachment->log_time, attachment->create_time,
                              attachment->data);
      summary.attachments_kept += 1;
    }
  }
  const StreamStatus& status = reader.status();
  summary.input_bytes = status.file_bytes;
  summary.input_was_complete = status.complete;
  summary.input_was_truncated = status.truncated;
  summary.input_was_corrupt = status.corrupt;
  summary.chunks_dropped = status.corrupt_chunks_skipped;
  summary.damaged_ranges = status.damaged_ranges;
  summary.damage = status.damage;
  summary.bytes_dropped = status.bytes_skipped + (status.file_bytes - status.valid_end_offset);
  summary.stop_reason = status.stop_reason;
  summary.messages_lost = status.messages_lost;
  if (status.corrupt || status.truncated) {
    summary.input_message_count = indexed_message_count(in_path);
    if (summary.input_message_count && *summary.input_message_count >= summary.messages_kept) {
      summary.messages_lost = *summary.input_message_count - summary.messages_kept;
      summary.messages_lost_exact = true;
    }
  }
  if (summary.messages_kept == 0 && (status.corrupt || status.truncated)) {
    std::string what = status.corrupt ? fmt::format("{} damaged range{} ({} bytes) skipped", status.damaged_ranges,
                                                    status.damaged_ranges == 1 ? "" : "s", summary.bytes_dropped)
                                      : std::string("the file ends before its first complete chunk");
    if (!status.damage.empty()) {
      what += "; first: ";
      what += status.damage.front().reason;
    } else if (!status.stop_reason.empty()) {
      what += "; ";
      what += status.stop_reason;
    }
    throw InputError(fmt::format("no message could be recovered ({}); nothing was written", what),
                     SourceLocation{in_path.string(), 0, 0},
                     "the damage leaves no complete chunk; check that this is the right file");
  }
  summary.output = writer.close();
  out.commit();
  return summary;
}

}  // namespace vtb::mcap
