#include "vtb/record/playback.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <sstream>

#include "vtb/core/error.hpp"
#include "vtb/record/recorder.hpp"

namespace vtb::record {

using nlohmann::json;

Playback::Playback(const ComponentContext& ctx) : Component(ctx) {}

void Playback::configure() {
  const Registry* registry = resources() != nullptr ? resources()->find<const Registry>() : nullptr;
  if (registry == nullptr) throw InputError("playback needs the payload registry (run it through `vtb`)");
  reader_ = std::make_unique<RecordingReader>(file_.value(), *registry);
  std::set<std::string> wanted;
  std::stringstream list(topics_.value());
  for (std::string t; std::getline(list, t, ',');) {
    if (!t.empty()) wanted.insert(t);
  }
  std::set<std::string> missing = wanted;
  ports_.assign(reader_->topics().size(), nullptr);
  for (std::size_t i = 0; i < reader_->topics().size(); ++i) {
    const RecordedTopic& t = reader_->topics()[i];
    if (t.type == nullptr || (!wanted.empty() && wanted.count(t.topic) == 0)) continue;
    ports_[i] = &adopt_output(registry->make_output(*t.type, *this, t.topic, "recorded " + t.schema_name, Frame(t.topic)));
    ports_[i]->set_role(t.info.role);
    if (keep_topics_.value()) ports_[i]->set_topic(t.topic);
    played_.push_back(t.topic);
    missing.erase(t.topic);
  }
  if (!missing.empty()) {
    throw InputError(fmt::format("{}: the recording has no playable topic '{}'", file_.value(), *missing.begin()));
  }
  declare_recorded_frames();
  rec_start_ = reader_->start_time() + seconds_to_ns(start_s_.value());
  rec_end_ = end_s_.value() > 0.0 ? reader_->start_time() + seconds_to_ns(end_s_.value()) : reader_->end_time();
  if (rec_end_ < rec_start_) throw InputError("playback: end_s lies before start_s");
}

void Playback::declare_recorded_frames() {
  const FrameTree recorded = reader_->frames(name());
  for (const FrameLink& l : recorded.links()) declare_frame(l.child, l.parent, l.T_parent_child);
}

TimeNs Playback::sim_time_of(TimeNs recorded) const {
  const double offset = static_cast<double>(recorded - rec_start_ + loop_offset_) / rate_.value();
  return sim_start_ + static_cast<TimeNs>(std::llround(offset));
}

void Playback::start(TimeNs start_time) {
  sim_start_ = start_time;
  cursor_.emplace(reader_->samples(played_, rec_start_, rec_end_));
  schedule_next();
}

void Playback::schedule_next() {
  pending_ = cursor_->next();
  if (!pending_ && loop_.value() && published_ > 0) {
    ++loops_;
    loop_offset_ += rec_end_ - rec_start_ + 1;
    cursor_.emplace(reader_->samples(played_, rec_start_, rec_end_));
    pending_ = cursor_->next();
  }
  if (pending_) request_wakeup(sim_time_of(pending_->sample.stamp));
}

void Playback::react(TimeNs now) {
  while (pending_ && sim_time_of(pending_->sample.stamp) <= now) {
    AnySample s = pending_->sample;
    if (rate_.value() != 1.0 || loop_offset_ != 0 || sim_start_ != rec_start_) s.stamp = sim_time_of(s.stamp);
    ports_[pending_->topic]->publish_any(s);
    ++published_;
    pending_ = cursor_->next();
    if (!pending_ && loop_.value()) {
      schedule_next();
      return;
    }
  }
  if (pending_) request_wakeup(sim_time_of(pending_->sample.stamp));
}

json Playback::report() const {
  return json{{"file", file_.value()}, {"published", published_}, {"loops", loops_}, {"topics", played_}};
}

std::vector<std::string> apply_replay(Scenario& scenario, const std::string& recording_path, const Registry& registry) {
  RecordingReader reader(recording_path, registry);
  std::set<std::string> topics;
  for (const auto& t : reader.topics()) {
    if (t.type != nullptr) topics.insert(t.topic);
  }
  // Replace the simulation's sources whose outputs were recorded: simulated sensors, the simulated
  // robot, and utility sources that nothing feeds (signal generators such as util.random_walk).
  auto fed = [&](const std::string& name) {
    return std::any_of(scenario.connections.begin(), scenario.connections.end(),
                       [&](const ConnectionSpec& c) { return c.consumer == name; });
  };
  auto component_of = [](const std::string& topic) { return topic.substr(0, topic.find('.')); };
  std::set<std::string> replaced;
  for (const auto& c : scenario.components) {
    const auto kind = registry.kind_of(c.type);
    const bool source = kind == ComponentKind::kSimulatedSensor || kind == ComponentKind::kSimulation ||
                        (kind == ComponentKind::kUtility && !fed(c.name));
    if (!source) continue;
    for (const auto& t : topics) {
      if (component_of(t) == c.name) replaced.insert(c.name);
    }
  }
  std::vector<ComponentSpec> kept;
  for (auto& c : scenario.components) {
    if (replaced.count(c.name) == 0) kept.push_back(std::move(c));
  }
  scenario.components = std::move(kept);
  // The replaced producers' recorded topics stand in for them (so that the record section can
  // select them as before); connections into replaced components go with them; connections from
  // replaced or absent producers are fed from the recording.
  std::set<std::string> played;
  for (const auto& t : topics) {
    if (replaced.count(component_of(t)) > 0) played.insert(t);
  }
  std::erase_if(scenario.connections, [&](const ConnectionSpec& c) { return replaced.count(c.consumer) > 0; });
  for (auto& c : scenario.connections) {
    if (scenario.find_component(c.producer) != nullptr) continue;
    const std::string topic = c.producer + "." + c.output;
    if (topics.count(topic) == 0) {
      throw InputError(fmt::format("replay: '{}' is neither a component of the scenario nor a topic of {}", topic,
                                   recording_path),
                       c.where, "`vtb log info " + recording_path + "` lists the recorded topics");
    }
    c.producer = "replay";
    c.output = topic;
    played.insert(topic);
  }
  if (played.empty()) {
    throw InputError(fmt::format("replay: nothing of {} can be fed from {}", scenario.path, recording_path),
                     std::nullopt,
                     "connect inputs to recorded topics (component.port names), or record the scenario's sources");
  }
  // Overrides and schedule entries that name replaced components no longer apply.
  remove_overrides_if(scenario, [&](const ParamAssignment& a) { return replaced.count(a.component) > 0; });
  std::erase_if(scenario.schedule, [&](const ScheduledChange& s) { return replaced.count(s.component) > 0; });

  ComponentSpec playback;
  playback.name = "replay";
  playback.type = "playback.mcap";
  playback.where = SourceLocation{recording_path};
  playback.type_where = playback.where;
  YAML::Node file_node(recording_path);
  playback.params.push_back(ComponentSpec::ParamEntry{"file", playback.where, ScenarioValue{file_node, playback.where}});
  std::string topic_list;
  for (const auto& t : played) topic_list += (topic_list.empty() ? "" : ",") + t;
  YAML::Node topics_node(topic_list);
  playback.params.push_back(ComponentSpec::ParamEntry{"topics", playback.where, ScenarioValue{topics_node, playback.where}});
  YAML::Node keep_node(true);
  playback.params.push_back(ComponentSpec::ParamEntry{"keep_topics", playback.where, ScenarioValue{keep_node, playback.where}});
  scenario.components.insert(scenario.components.begin(), std::move(playback));
  return {replaced.begin(), replaced.end()};
}

void register_record_types(Registry& registry) {
  registry.add_component<Playback>("playback.mcap", ComponentKind::kVirtualSensor,
                                   "Plays a vtb recording (MCAP): one output per recorded topic (port name = topic), "
                                   "samples published at their recorded times; a virtual sensor.");
  registry.add_section("record", [](const ScenarioValue& section, Scenario& scenario, Resources& resources) {
    resources.put(std::make_shared<RecordOptions>(parse_record_section(section, scenario.path)));
  });
}

}  // namespace vtb::record
