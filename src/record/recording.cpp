#include "vtb/record/recording.hpp"

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/record/payload_text.hpp"

namespace vtb::record {

using nlohmann::json;

namespace {
mcap::WriterOptions with_profile(mcap::WriterOptions options) {
  if (options.profile.empty()) options.profile = std::string(kProfile);
  return options;
}
}  // namespace

RecordingWriter::RecordingWriter(const std::filesystem::path& path, mcap::WriterOptions options)
    : writer_(path, with_profile(std::move(options))) {}

RecordingWriter::~RecordingWriter() = default;

std::size_t RecordingWriter::add_topic(const std::string& topic, const PayloadType& type, const TopicInfo& info) {
  auto it = schemas_.find(type.name);
  if (it == schemas_.end()) {
    const json schema = json{{"$schema", "https://json-schema.org/draft/2020-12/schema"},
                             {"title", type.name},
                             {"type", "object"},
                             {"properties", {{"frame", {{"type", "string"}}}, {"data", type.schema}}},
                             {"required", {"frame", "data"}}};
    it = schemas_.emplace(type.name, writer_.add_schema(type.name, "jsonschema", schema.dump())).first;
  }
  std::map<std::string, std::string> metadata{{"vtb.payload", type.name}};
  if (info.role != OutputRole::kData) metadata.emplace("vtb.role", std::string(to_string(info.role)));
  if (info.producer_kind) metadata.emplace("vtb.producer_kind", std::string(to_string(*info.producer_kind)));
  if (!info.source.empty()) metadata.emplace("vtb.source", info.source);
  const auto channel = writer_.add_channel(topic, "json", it->second, metadata);
  topics_.push_back(Topic{channel});
  return topics_.size() - 1;
}

std::size_t RecordingWriter::add_view_topic(const std::string& topic, const std::string& schema_name,
                                            const json& schema) {
  auto it = schemas_.find(schema_name);
  if (it == schemas_.end()) it = schemas_.emplace(schema_name, writer_.add_schema(schema_name, "jsonschema", schema.dump())).first;
  const auto channel = writer_.add_channel(topic, "json", it->second, {{"vtb.view", "true"}});
  topics_.push_back(Topic{channel});
  return topics_.size() - 1;
}

void RecordingWriter::write(std::size_t topic, const AnySample& sample) {
  if (sample.stamp < 0) {
    throw RuntimeError(fmt::format("cannot record a sample stamped before time 0 ({} ns)", sample.stamp));
  }
  // {"frame":"...","data":<payload>}: the payload text comes from payload_text.hpp.
  buffer_ = "{\"frame\":";
  buffer_ += json(sample.frame.name()).dump();
  buffer_ += ",\"data\":";
  append_payload_text(*sample.type, sample.payload.get(), buffer_);
  buffer_ += '}';
  Topic& t = topics_.at(topic);
  const auto stamp = static_cast<mcap::Timestamp>(sample.stamp);
  writer_.write(t.channel, stamp, stamp, t.sequence++, buffer_);
  payload_bytes_ += buffer_.size();
}

void RecordingWriter::write_view(std::size_t topic, TimeNs stamp, const json& message) {
  buffer_ = message.dump();
  Topic& t = topics_.at(topic);
  const auto ts = static_cast<mcap::Timestamp>(std::max<TimeNs>(stamp, 0));
  writer_.write(t.channel, ts, ts, t.sequence++, buffer_);
}

void RecordingWriter::write_metadata(const std::string& name, const std::map<std::string, std::string>& values) {
  writer_.write_metadata(name, values);
}

void RecordingWriter::write_frames(const FrameTree& frames) { write_metadata("vtb.frames", {{"links", frames.to_json().dump()}}); }

void RecordingWriter::write_attachment(const std::string& name, const std::string& media_type, std::string_view data) {
  writer_.write_attachment(name, media_type, 0, 0,
                           std::span<const std::byte>(reinterpret_cast<const std::byte*>(data.data()), data.size()));
}

mcap::WriterSummary RecordingWriter::close() { return writer_.close(); }

AnySample decode_message(const PayloadType& type, std::string_view json_text, TimeNs stamp) {
  // Fast path for the form RecordingWriter writes: {"frame":"<plain name>","data":<payload>}.
  constexpr std::string_view kFrame = "{\"frame\":\"";
  constexpr std::string_view kData = "\",\"data\":";
  if (json_text.starts_with(kFrame) && json_text.ends_with('}')) {
    const std::size_t frame_end = json_text.find('"', kFrame.size());
    if (frame_end != std::string_view::npos && json_text.substr(kFrame.size(), frame_end - kFrame.size()).find('\\') == std::string_view::npos &&
        json_text.substr(frame_end, kData.size()) == kData) {
      const std::string_view frame = json_text.substr(kFrame.size(), frame_end - kFrame.size());
      const std::string_view payload = json_text.substr(frame_end + kData.size(),
                                                        json_text.size() - 1 - frame_end - kData.size());
      try {
        return AnySample{stamp, Frame(frame), parse_payload_text(type, payload), &type};
      } catch (const std::exception&) {
        // Not in the fast form after all: the general parser below gives the precise error.
      }
    }
  }
  json message;
  try {
    message = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw InputError(fmt::format("message is not valid JSON: {}", e.what()));
  }
  if (!message.is_object() || !message.contains("data")) {
    throw InputError("message is not a vtb sample ({\"frame\": ..., \"data\": ...})");
  }
  const auto frame = message.value("frame", std::string{});
  return AnySample{stamp, Frame(frame), type.decode(message["data"]), &type};
}

namespace {
/// The indexed reader, or an error whose hint is the command that repairs the file.
mcap::IndexedReader open_indexed(const std::filesystem::path& path) {
  try {
    return mcap::IndexedReader::open(path);
  } catch (const InputError& e) {
    if (!std::filesystem::is_regular_file(path)) throw;
    throw InputError(e.message(), e.where(),
                     fmt::format("if it is a recording cut short, `vtb log recover {} FIXED.mcap` writes its intact part "
                                 "to a valid file",
                                 path.string()));
  }
}
}  // namespace

RecordingReader::RecordingReader(const std::filesystem::path& path, const Registry& registry)
    : path_(path), reader_(open_indexed(path)) {
  for (const auto& [id, channel] : reader_.summary().channels) {
    RecordedTopic t;
    t.topic = channel.channel.topic;
    t.schema_name = channel.schema_name;
    t.message_count = channel.message_count;
    const bool view = channel.channel.metadata.count("vtb.view") > 0;
    if (!view && channel.channel.message_encoding == "json") t.type = registry.find_payload(channel.schema_name);
    const auto& meta = channel.channel.metadata;
    if (const auto role = meta.find("vtb.role"); role != meta.end()) t.info.role = parse_output_role(role->second);
    if (const auto kind = meta.find("vtb.producer_kind"); kind != meta.end())
      t.info.producer_kind = parse_component_kind(kind->second);
    if (const auto source = meta.find("vtb.source"); source != meta.end()) t.info.source = source->second;
    channel_to_topic_[id] = topics_.size();
    topics_.push_back(std::move(t));
  }
}

std::optional<std::size_t> RecordingReader::find_topic(std::string_view topic) const {
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    if (topics_[i].topic == topic) return i;
  }
  return std::nullopt;
}

TimeNs RecordingReader::start_time() const { return static_cast<TimeNs>(reader_.summary().message_start_time); }
TimeNs RecordingReader::end_time() const { return static_cast<TimeNs>(reader_.summary().message_end_time); }

std::map<std::string, std::string> RecordingReader::metadata(const std::string& name) {
  for (const auto& index : reader_.summary().metadata) {
    if (index.name == name) return reader_.read_metadata(index).metadata;
  }
  return {};
}

FrameTree RecordingReader::frames(const std::string& declared_by) {
  const auto meta = metadata("vtb.frames");
  const auto links = meta.find("links");
  if (links == meta.end()) return {};  // a recording made before frames were recorded
  try {
    return FrameTree::from_json(nlohmann::json::parse(links->second), declared_by);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: the metadata vtb.frames is not JSON: {}", path_.string(), e.what()));
  }
}

RecordingReader::Cursor RecordingReader::samples(const std::vector<std::string>& topics, TimeNs start, TimeNs end) {
  mcap::MessageFilter filter;
  if (topics.empty()) {
    for (const auto& t : topics_) {
      if (t.type != nullptr) filter.topics.push_back(t.topic);
    }
  } else {
    for (const auto& name : topics) {
      const auto index = find_topic(name);
      if (!index) throw InputError(fmt::format("{}: the recording has no topic '{}'", path_.string(), name));
      if (topics_[*index].type == nullptr) {
        throw InputError(fmt::format("{}: topic '{}' has schema '{}', which this vtb cannot decode", path_.string(), name,
                                     topics_[*index].schema_name));
      }
      filter.topics.push_back(name);
    }
  }
  filter.start_time = static_cast<mcap::Timestamp>(std::max<TimeNs>(start, 0));
  filter.end_time = static_cast<mcap::Timestamp>(end);
  return Cursor(*this, reader_.messages(filter));
}

std::optional<RecordedSample> RecordingReader::Cursor::next() {
  std::optional<mcap::Message> message;
  try {
    message = cursor_.next();
  } catch (const InputError& e) {
    // A corrupt chunk met while replaying: bad input, with the command that salvages the rest.
    if (!e.suggestion().empty()) throw;
    throw InputError(e.message(), e.where(),
                     fmt::format("`vtb log recover {} FIXED.mcap` writes every intact chunk to a valid file",
                                 reader_->path_.string()));
  }
  if (!message) return std::nullopt;
  const std::size_t topic = reader_->channel_to_topic_.at(message->channel_id);
  const RecordedTopic& t = reader_->topics_[topic];
  try {
    return RecordedSample{topic, decode_message(*t.type, message->data_as_string(), static_cast<TimeNs>(message->log_time))};
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: topic '{}', message at {} ns: {}", reader_->path_.string(), t.topic,
                                 message->log_time, e.message()));
  }
}

std::string RecordingAttachments::read(const std::string& name) const {
  auto reader = mcap::IndexedReader::open(path_);
  std::string names;
  for (const auto& index : reader.summary().attachments) {
    if (index.name == name) {
      const auto attachment = reader.read_attachment(index);
      return std::string(reinterpret_cast<const char*>(attachment.data.data()), attachment.data.size());
    }
    names += (names.empty() ? "" : ", ") + index.name;
  }
  throw InputError(fmt::format("{} has no attachment '{}'", path_.string(), name), std::nullopt,
                   names.empty() ? std::string("the recording has no attachments") : "attachments there: " + names);
}

}  // namespace vtb::record
