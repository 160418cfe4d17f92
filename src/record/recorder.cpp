#include "vtb/record/recorder.hpp"

#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <limits>

#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/core/version.hpp"
#include "vtb/record/foxglove.hpp"
#include "vtb/record/recording_frames.hpp"

namespace vtb::record {

using nlohmann::json;

void RecordOptions::validate() const {
  if (file.empty()) throw InputError("the recording needs a file name (record: {file: run.mcap} or --record FILE)");
  if (!(chunk_s > 0.0) || chunk_s > 3600.0) throw InputError("record.chunk_s must be in (0, 3600] seconds");
  if (!(max_rate_hz >= 0.0)) throw InputError("record.max_rate_hz must be >= 0 (0 = every sample)");
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    throw InputError(fmt::format("record.jpeg_quality {} must lie in 1..100", jpeg_quality));
  }
  try {
    geodetic_origin.validate();
  } catch (const InputError& e) {
    throw InputError(std::string("record.geodetic_origin: ") + e.what());
  }
}

mcap::Compression parse_compression(const std::string& name) {
  if (name == "zstd") return mcap::Compression::kZstd;
  if (name == "lz4") return mcap::Compression::kLz4;
  if (name == "none" || name.empty()) return mcap::Compression::kNone;
  throw InputError(fmt::format("unknown compression '{}'", name), std::nullopt,
                   suggestion_for(name, {"zstd", "lz4", "none"}));
}

RecordOptions parse_record_section(const ScenarioValue& section, const std::string& file) {
  RecordOptions o;
  const YAML::Node& node = section.node;
  if (!node.IsMap()) throw InputError("the 'record' section must be a mapping", section.where);
  const std::vector<std::string> keys{"file", "topics", "compression", "chunk_s", "foxglove", "max_rate_hz", "geodetic_origin",
                                      "images", "jpeg_quality"};
  for (auto it = node.begin(); it != node.end(); ++it) {
    const auto key = it->first.as<std::string>();
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      throw InputError(fmt::format("unknown key '{}' in the record section", key), location_of(it->first, file),
                       suggestion_for(key, keys));
    }
  }
  try {
    if (node["file"]) o.file = node["file"].as<std::string>();
    if (node["topics"]) {
      if (!node["topics"].IsSequence()) throw InputError("record.topics must be a list", location_of(node["topics"], file));
      for (const auto& t : node["topics"]) {
        o.topics.push_back(t.as<std::string>());
        o.topics_where.push_back(location_of(t, file));
      }
    }
    if (node["compression"]) {
      try {
        o.compression = parse_compression(node["compression"].as<std::string>());
      } catch (const InputError& e) {
        throw e.located(location_of(node["compression"], file));
      }
    }
    if (node["chunk_s"]) o.chunk_s = node["chunk_s"].as<double>();
    if (node["foxglove"]) o.foxglove = node["foxglove"].as<bool>();
    if (node["max_rate_hz"]) o.max_rate_hz = node["max_rate_hz"].as<double>();
    if (node["images"]) {
      try {
        o.images = parse_image_view_format(node["images"].as<std::string>());
      } catch (const InputError& e) {
        throw e.located(location_of(node["images"], file));
      }
    }
    if (node["jpeg_quality"]) {
      o.jpeg_quality = node["jpeg_quality"].as<int>();
      if (o.jpeg_quality < 1 || o.jpeg_quality > 100) {
        throw InputError("record.jpeg_quality must lie in 1..100", location_of(node["jpeg_quality"], file));
      }
    }
    if (const YAML::Node origin = node["geodetic_origin"]) {
      if (!origin.IsMap()) throw InputError("record.geodetic_origin must be a mapping", location_of(origin, file));
      const std::vector<std::string> origin_keys{"latitude_deg", "longitude_deg", "altitude_m", "radius_m"};
      for (auto it = origin.begin(); it != origin.end(); ++it) {
        const auto key = it->first.as<std::string>();
        if (std::find(origin_keys.begin(), origin_keys.end(), key) == origin_keys.end()) {
          throw InputError(fmt::format("unknown key '{}' in record.geodetic_origin", key), location_of(it->first, file),
                           suggestion_for(key, origin_keys));
        }
      }
      GeodeticOrigin& g = o.geodetic_origin;
      if (origin["latitude_deg"]) g.latitude_deg = origin["latitude_deg"].as<double>();
      if (origin["longitude_deg"]) g.longitude_deg = origin["longitude_deg"].as<double>();
      if (origin["altitude_m"]) g.altitude_m = origin["altitude_m"].as<double>();
      if (origin["radius_m"]) g.radius_m = origin["radius_m"].as<double>();
      try {
        g.validate();
      } catch (const InputError& e) {
        throw e.located(location_of(origin, file));
      }
    }
  } catch (const YAML::Exception& e) {
    throw InputError("bad value in the record section: " + e.msg, location_of(node, file));
  }
  return o;
}

GeodeticOrigin geodetic_origin_of(const Scenario& scenario) {
  const YAML::Node& node = scenario.record.node;
  if (!node.IsDefined() || node.IsNull()) return GeodeticOrigin{};
  return parse_record_section(scenario.record, scenario.path).geodetic_origin;
}

json board_parameters(const Board& board) {
  json params = json::object();
  for (const Component* c : board.order()) {
    json p = json::object();
    for (const auto& param : c->params()) p[param->name()] = param->value_json();
    params[c->name()] = {{"type", c->type()}, {"params", p}, {"stream_seed", c->stream_seed()}};
  }
  return params;
}

struct Recorder::State {
  OutputFile output;  // the recording is written beside its destination and renamed by close()
  RecordingWriter writer;
  bool closed = false;
  std::uint64_t messages = 0;
  std::uint64_t topics = 0;
  // The fixed transforms' channel, added with the first view message (a recording without views
  // has no transform tree to show).
  std::optional<FixedTransforms> fixed_transforms;
  std::optional<std::size_t> fixed_topic;
  State(const std::filesystem::path& path, mcap::WriterOptions options)
      : output(path, "recording"), writer(output.temp_path(), std::move(options)) {}

  void write_fixed_transforms(TimeNs stamp) {
    const json message = fixed_transforms->due(stamp);
    if (message.is_null()) return;
    if (!fixed_topic) {
      fixed_topic = writer.add_view_topic(std::string(FixedTransforms::kTopic), std::string(FixedTransforms::schema_name()),
                                          FixedTransforms::schema());
    }
    writer.write_view(*fixed_topic, stamp, message);
  }
};

namespace {
/// "a.b" names topic a.b; "a.*" every topic starting with "a."; "*" every topic.
bool matches(const std::string& pattern, const std::string& topic) {
  if (pattern == "*" || pattern == topic) return true;
  return pattern.ends_with(".*") && topic.starts_with(std::string_view(pattern).substr(0, pattern.size() - 1));
}

bool selected(const std::vector<std::string>& patterns, const std::string& topic) {
  return patterns.empty() || std::any_of(patterns.begin(), patterns.end(), [&](const auto& p) { return matches(p, topic); });
}

std::string iso_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return buffer;
}
}  // namespace

void check_selection(const Board& board, const RecordOptions& options) {
  options.validate();
  std::vector<std::string> known;
  for (const Component* c : board.order()) {
    for (const auto& out : c->outputs()) known.push_back(out->topic());
  }
  for (std::size_t i = 0; i < options.topics.size(); ++i) {
    const std::string& pattern = options.topics[i];
    if (std::any_of(known.begin(), known.end(), [&](const auto& t) { return matches(pattern, t); })) continue;
    throw InputError(fmt::format("record.topics: no output '{}' on the board", pattern),
                     i < options.topics_where.size() ? std::optional(options.topics_where[i]) : std::nullopt,
                     suggestion_for(pattern, known));
  }
}

namespace {
/// The channel metadata of an output: its role, its producer's kind and the topic that feeds the
/// producer's only connected trigger input.
TopicInfo topic_info(const Board& board, const OutputBase& out) {
  TopicInfo info{.role = out.role(), .producer_kind = board.kind_of(out.owner()), .source = {}};
  int triggers = 0;
  for (const auto& in : out.owner().inputs()) {
    if (in->kind() != InputKind::kTrigger || !in->connected()) continue;
    ++triggers;
    info.source = in->source()->topic();
  }
  if (triggers != 1) info.source.clear();
  return info;
}
}  // namespace

Recorder::Recorder(Board& board, const RecordOptions& options, const json& run_metadata) {
  check_selection(board, options);
  mcap::WriterOptions writer_options;
  writer_options.compression = options.compression;
  writer_options.max_chunk_duration_ns = static_cast<mcap::Timestamp>(seconds_to_ns(options.chunk_s));
  state_ = std::make_shared<State>(options.file, writer_options);

  // Metadata first: a recording that is cut short still says what it is.
  state_->writer.write_metadata("vtb.scenario", {{"path", board.scenario().path}, {"text", board.scenario().text}});
  std::map<std::string, std::string> run{{"seed", std::to_string(board.scenario().seed)},
                                         {"vtb_version", std::string(version())},
                                         {"git_revision", std::string(git_revision())},
                                         {"start_wall_time", iso_now()},
                                         {"parameters", board_parameters(board).dump()}};
  for (const auto& [key, value] : run_metadata.items()) run[key] = value.is_string() ? value.get<std::string>() : value.dump();
  state_->writer.write_metadata("vtb.run", run);

  // The board's fixed frames, for playback (the same tree in a replay).
  state_->writer.write_frames(board.frames());

  // Foxglove: the recording's transform tree (recording_frames.hpp) and where the map lies on the
  // planet (for foxglove.LocationFix).
  auto foxglove_options = std::make_shared<FoxgloveOptions>();
  foxglove_options->origin = options.geodetic_origin;
  foxglove_options->images = options.images;
  foxglove_options->jpeg_quality = options.jpeg_quality;
  const RecordingFrames frames = plan_recording_frames(board, [&](const OutputBase& out) {
    return selected(options.topics, out.topic());
  });
  state_->fixed_transforms.emplace(*frames.fixed, foxglove_options->fixed_period_ns);

  for (const Component* c : board.order()) {
    for (const auto& out : c->outputs()) {
      const std::string topic = out->topic();
      if (!selected(options.topics, topic)) continue;
      const std::size_t id = state_->writer.add_topic(topic, out->type(), topic_info(board, *out));
      ++state_->topics;
      std::weak_ptr<State> weak = state_;
      struct Views {
        std::vector<FoxgloveView> views;
        std::vector<std::size_t> topics;
        bool tried = false;
      };
      auto views = std::make_shared<Views>();
      const bool foxglove = options.foxglove;
      // A GPS fix's LocationFix is at the receiver's antenna when the producer is a mounted
      // receiver (its name is a frame), else at base_link (error models, the Visual GPS, data sets).
      TopicFrames topic_frames;
      if (frames.fixed->contains(c->name())) topic_frames.location_frame = c->name();
      topic_frames.moving = frames.moving_of(*out);
      topic_frames.fixed = frames.fixed;
      const TimeNs min_interval = options.max_rate_hz > 0.0 ? seconds_to_ns(1.0 / options.max_rate_hz) : 0;
      auto last = std::make_shared<TimeNs>(std::numeric_limits<TimeNs>::min());
      out->add_tap([weak, id, topic, views, foxglove, foxglove_options, topic_frames, min_interval, last](
                       const OutputBase&, const AnySample& sample) {
        auto s = weak.lock();
        if (!s || s->closed) return;
        if (min_interval > 0) {
          if (*last != std::numeric_limits<TimeNs>::min() && sample.stamp - *last < min_interval) return;
          *last = sample.stamp;
        }
        s->writer.write(id, sample);
        ++s->messages;
        if (!foxglove) return;
        if (!views->tried) {
          views->tried = true;
          views->views = foxglove_views(sample, topic_frames, *foxglove_options);
          for (const auto& v : views->views) {
            views->topics.push_back(s->writer.add_view_topic(topic + v.topic_suffix, v.schema_name, v.schema));
          }
        }
        if (!views->views.empty() || s->fixed_topic) s->write_fixed_transforms(sample.stamp);
        for (std::size_t k = 0; k < views->views.size(); ++k) {
          const json message = views->views[k].convert(sample);
          if (!message.is_null()) s->writer.write_view(views->topics[k], sample.stamp, message);
        }
      });
    }
  }
}

Recorder::~Recorder() {
  if (state_ && !state_->closed) {
    try {
      (void)close_partial();
    } catch (...) {
      // Destructors must not throw; close() reports errors to callers that call it.
    }
  }
}

RecorderSummary Recorder::close() {
  if (state_->closed) return {};
  state_->closed = true;
  const std::uint64_t payload = state_->writer.payload_bytes();
  const auto summary = state_->writer.close();
  state_->output.commit();
  return RecorderSummary{state_->messages, state_->topics, payload, summary.file_bytes};
}

std::optional<std::filesystem::path> Recorder::close_partial() {
  if (state_->closed) return std::nullopt;
  state_->closed = true;
  (void)state_->writer.close();
  if (state_->messages == 0) return std::nullopt;  // nothing worth keeping: the temporary file goes
  return state_->output.keep_partial();
}

}  // namespace vtb::record
