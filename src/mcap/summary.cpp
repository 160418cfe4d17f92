// read_summary(): from the index when the file has a valid one, by streaming otherwise.

#include <algorithm>

#include "vtb/core/error.hpp"
#include "vtb/mcap/reader.hpp"

namespace vtb::mcap {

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
