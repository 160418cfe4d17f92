// read_summary(): from the index when the file has a valid one, by streaming otherwise.

#include <algorithm>

#include "vtb/core/error.hpp"
#include "vtb/mcap/reader.hpp"

namespace vtb::mcap {

FileSummary read_summary(const std::filesystem::path& path, ReaderOptions options) {
  std::string index_error;
  try {
    return IndexedReader::open(path, options).summary();
  } catch (const InputError& error) {
    // Not finished, or a damaged index: fall back to streaming (which reports its own errors).
    index_error = error.message();
  }
  StreamReaderOptions stream_options;
  static_cast<ReaderOptions&>(stream_options) = options;
  stream_options.allow_truncation = true;
  stream_options.resync = true;
  auto reader = StreamReader::open(path, stream_options);
  FileSummary summary;
  summary.header = reader.header();
  std::map<ChannelId, std::uint64_t> counts;
  while (auto record = reader.next_record()) {
    // Not stopped at a DataEnd: the summary section holds no Message, Chunk, Metadata or
    // Attachment record, and a damaged record may read as a DataEnd.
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
  const StreamStatus& status = reader.status();
  summary.truncated = status.truncated;
  summary.corrupt = status.corrupt;
  summary.damage = status.damage;
  summary.damaged_ranges = status.damaged_ranges;
  summary.damaged_bytes = status.bytes_skipped;
  for (const auto& range : status.damage) {
    if (!range.chunk && range.offset + range.length == status.file_bytes) summary.damaged_bytes += range.length;  // the unread tail
  }
  // A file that streams to its footer although the indexed reader refused it: the summary
  // section (or the footer's pointer to it) is what is damaged.
  if (status.complete) summary.index_problem = index_error;
  return summary;
}

}  // namespace vtb::mcap
