#include "vtb/record/recorder.hpp"

#include <fmt/format.h>

#include <chrono>
#include <ctime>
#include <limits>

#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/core/version.hpp"
#include "vtb/record/foxglove.hpp"

namespace vtb::record {

using nlohmann::json;

void RecordOptions::validate() const {
  if (file.empty()) throw InputError("the recording needs a file name (record: {file: run.mcap} or --record FILE)");
  if (!(chunk_s > 0.0) || chunk_s > 3600.0) throw InputError("record.chunk_s must be in (0, 3600] seconds");
  if (!(max_rate_hz >= 0.0)) throw InputError("record.max_rate_hz must be >= 0 (0 = every sample)");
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
  const std::vector<std::string> keys{"file", "topics", "compression", "chunk_s", "foxglove", "max_rate_hz"};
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
      for (const auto& t : node["topics"]) o.topics.push_back(t.as<std::string>());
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
  } catch (const YAML::Exception& e) {
    throw InputError("bad value in the record section: " + e.msg, location_of(node, file));
  }
  return o;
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
  RecordingWriter writer;
  bool closed = false;
  std::uint64_t messages = 0;
  std::uint64_t topics = 0;
  State(const std::filesystem::path& path, mcap::WriterOptions options) : writer(path, std::move(options)) {}
};

namespace {
bool selected(const std::vector<std::string>& patterns, const std::string& topic, const std::string& component) {
  if (patterns.empty()) return true;
  for (const auto& p : patterns) {
    if (p == topic || p == "*" || p == component + ".*") return true;
  }
  return false;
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

Recorder::Recorder(Board& board, const RecordOptions& options, const json& run_metadata) {
  options.validate();
  mcap::WriterOptions writer_options;
  writer_options.compression = options.compression;
  writer_options.max_chunk_duration_ns = static_cast<mcap::Timestamp>(seconds_to_ns(options.chunk_s));
  std::error_code ec;
  if (options.file.has_parent_path()) std::filesystem::create_directories(options.file.parent_path(), ec);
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

  std::vector<std::string> known;
  for (const Component* c : board.order()) {
    for (const auto& out : c->outputs()) {
      const std::string topic = c->name() + "." + out->name();
      known.push_back(topic);
      if (!selected(options.topics, topic, c->name())) continue;
      const std::size_t id = state_->writer.add_topic(topic, out->type());
      ++state_->topics;
      std::weak_ptr<State> weak = state_;
      struct View {
        std::optional<FoxgloveView> view;
        std::size_t topic = 0;
        bool tried = false;
      };
      auto view = std::make_shared<View>();
      const bool foxglove = options.foxglove;
      const TimeNs min_interval = options.max_rate_hz > 0.0 ? seconds_to_ns(1.0 / options.max_rate_hz) : 0;
      auto last = std::make_shared<TimeNs>(std::numeric_limits<TimeNs>::min());
      out->add_tap([weak, id, topic, view, foxglove, min_interval, last](const OutputBase&, const AnySample& sample) {
        auto s = weak.lock();
        if (!s || s->closed) return;
        if (min_interval > 0) {
          if (*last != std::numeric_limits<TimeNs>::min() && sample.stamp - *last < min_interval) return;
          *last = sample.stamp;
        }
        s->writer.write(id, sample);
        ++s->messages;
        if (!foxglove) return;
        if (!view->tried) {
          view->tried = true;
          view->view = foxglove_view(sample);
          if (view->view) view->topic = s->writer.add_view_topic(topic + std::string(kFoxgloveSuffix), view->view->schema_name, view->view->schema);
        }
        if (view->view) s->writer.write_view(view->topic, sample.stamp, view->view->convert(sample));
      });
    }
  }
  for (const auto& pattern : options.topics) {
    if (pattern == "*") continue;
    const auto dot = pattern.find(".*");
    bool matched = false;
    for (const auto& t : known) {
      matched = matched || t == pattern || (dot != std::string::npos && t.rfind(pattern.substr(0, dot + 1), 0) == 0);
    }
    if (!matched) {
      throw InputError(fmt::format("record.topics: no output '{}' on the board", pattern), std::nullopt,
                       suggestion_for(pattern, known));
    }
  }
}

Recorder::~Recorder() {
  if (state_ && !state_->closed) {
    try {
      close();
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
  return RecorderSummary{state_->messages, state_->topics, payload, summary.file_bytes};
}

}  // namespace vtb::record
