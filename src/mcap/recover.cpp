#include <map>
#include <system_error>

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/mcap/reader.hpp"
#include "vtb/mcap/writer.hpp"

namespace vtb::mcap {

RecoverySummary recover(const std::filesystem::path& in_path, const std::filesystem::path& out_path,
                        const RecoveryOptions& options) {
  std::error_code error;
  if (std::filesystem::equivalent(in_path, out_path, error)) {
    throw InputError("recover() cannot write its output over its input", SourceLocation{out_path.string(), 0, 0},
                     "choose another output path");
  }
  StreamReaderOptions read_options;
  read_options.allow_truncation = true;
  read_options.skip_corrupt_chunks = true;
  auto reader = StreamReader::open(in_path, read_options);

  WriterOptions write_options = options.writer;
  if (write_options.profile.empty()) write_options.profile = reader.header().profile;
  Writer writer(out_path, write_options);

  RecoverySummary summary;
  std::map<SchemaId, SchemaId> schema_ids;    // input id -> output id
  std::map<ChannelId, ChannelId> channel_ids;  // input id -> output id
  bool in_summary = false;
  while (auto record = reader.next_record()) {
    if (std::holds_alternative<DataEnd>(record->record)) in_summary = true;
    if (in_summary) continue;  // the summary is rebuilt by the writer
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
  summary.chunks_dropped = status.corrupt_chunks_skipped;
  summary.bytes_dropped = status.bytes_skipped + (status.file_bytes - status.valid_end_offset);
  summary.stop_reason = status.truncation_reason;
  summary.output = writer.close();
  return summary;
}

}  // namespace vtb::mcap
