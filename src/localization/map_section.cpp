#include "vtb/localization/map_section.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <memory>
#include <string_view>

#include "vtb/core/excerpt.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/map_from_world.hpp"
#include "vtb/world/world.hpp"

namespace vtb::localization {

namespace {

struct MapContext {
  const Scenario& scenario;
  Resources& resources;
};

using MapSource = std::function<LandmarkMap(const YAML::Node& value, const SourceLocation& where, MapContext& ctx)>;

std::string scalar(const YAML::Node& value, const SourceLocation& where, std::string_view key) {
  if (!value.IsScalar() || value.Scalar().empty()) {
    throw InputError(fmt::format("map.{} must be a non-empty string", key), where);
  }
  return value.Scalar();
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

LandmarkMap from_file(const YAML::Node& value, const SourceLocation& where, MapContext& ctx) {
  std::filesystem::path path = scalar(value, where, "file");
  if (path.is_relative()) path = std::filesystem::path(ctx.scenario.path).parent_path() / path;
  if (!std::filesystem::exists(path)) {
    throw InputError(fmt::format("map file {} does not exist", path.string()), where,
                     "paths are relative to the scenario file");
  }
  return LandmarkMap::read(path);  // errors name the map file and line
}

LandmarkMap from_attachment(const YAML::Node& value, const SourceLocation& where, MapContext& ctx) {
  const std::string name = scalar(value, where, "attachment");
  const auto* attachments = ctx.resources.find<Attachments>();
  if (attachments == nullptr) {
    throw InputError(fmt::format("map.attachment '{}' needs a recording to read it from", name), where,
                     "run the scenario with `vtb replay RECORDING.mcap --scenario ...`, or use map.file");
  }
  std::string text;
  try {
    text = attachments->read(name);
  } catch (const InputError& e) {
    throw e.located(where);
  }
  const std::string source = attachments->source() + ":" + name;
  if (ends_with(name, ".geojson") || ends_with(name, ".json")) return LandmarkMap::from_geojson(text, source);
  if (ends_with(name, ".csv")) return LandmarkMap::from_csv(text, source);
  throw InputError(fmt::format("map.attachment '{}': cannot tell the format from the name", name), where,
                   "attachments named *.csv, *.geojson or *.json are read");
}

/// The "remote sensing" map made from the world's truth catalogue with map errors
/// (map_from_world; the same block `vtb map from-world` reads).
LandmarkMap from_world(const YAML::Node& value, const SourceLocation& where, MapContext& ctx) {
  const auto* world = ctx.resources.find<world::World>();
  if (world == nullptr) {
    throw InputError("map.from_world needs a world", where, "add a `world:` section to the scenario");
  }
  MapFromWorldSection block = read_from_world_block(value, where, ctx.scenario);
  if (!block.seed_given) block.config.seed = derive_seed(ctx.scenario.seed, "map.from_world");
  return map_from_world(*world, block.config).map;
}

// The map sources by key.
const std::vector<std::pair<std::string, MapSource>>& map_sources() {
  static const std::vector<std::pair<std::string, MapSource>> sources{
      {"file", from_file}, {"attachment", from_attachment}, {"from_world", from_world}};
  return sources;
}

}  // namespace

namespace {

struct ChosenSource {
  const MapSource* source = nullptr;
  std::string key;
  YAML::Node value;  // by value: yaml-cpp's iterators hand out temporaries
  SourceLocation where;
};

// The one source key of the map section (unknown keys and two sources are errors).
ChosenSource choose_source(const ScenarioValue& section, const Scenario& scenario) {
  const YAML::Node& node = section.node;
  if (!node.IsMap()) {
    throw InputError("the 'map' section must be a mapping, e.g. `map: {file: map.csv}`", section.where);
  }
  std::vector<std::string> keys;
  for (const auto& [key, source] : map_sources()) keys.push_back(key);
  ChosenSource chosen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    const SourceLocation where = location_of(it->first, scenario.path);
    const auto found = std::find_if(map_sources().begin(), map_sources().end(),
                                    [&](const auto& entry) { return entry.first == key; });
    if (found == map_sources().end()) {
      throw InputError(fmt::format("unknown key {} in the map section", quote_excerpt(key)), where, suggestion_for(key, keys));
    }
    if (chosen.source != nullptr) {
      throw InputError(fmt::format("the map section has both '{}' and '{}'", chosen.key, key), where,
                       "give exactly one map source");
    }
    chosen.source = &found->second;
    chosen.value = it->second;
    chosen.where = location_of(it->second, scenario.path);
    chosen.key = key;
  }
  if (chosen.source == nullptr) {
    throw InputError("the map section names no map", section.where, "give one of: file, attachment, from_world");
  }
  return chosen;
}

}  // namespace

MapFromWorldSection read_from_world_block(const YAML::Node& value, const SourceLocation& where,
                                          const Scenario& scenario) {
  MapFromWorldSection block;
  if (value.IsMap()) {
    read_map_from_world_options(value, scenario.path, "map.from_world", block.config);
    block.seed_given = value["seed"].IsDefined();
  } else if (!value.IsNull()) {
    throw InputError("map.from_world must be a mapping of map error settings (or empty for the defaults)", where);
  }
  return block;
}

std::optional<MapFromWorldSection> read_from_world_section(const Scenario& scenario) {
  if (!scenario.map.node.IsDefined() || scenario.map.node.IsNull()) return std::nullopt;
  const ChosenSource chosen = choose_source(scenario.map, scenario);
  if (chosen.key != "from_world") return std::nullopt;
  return read_from_world_block(chosen.value, chosen.where, scenario);
}

void handle_map_section(const ScenarioValue& section, Scenario& scenario, Resources& resources) {
  const ChosenSource chosen = choose_source(section, scenario);
  MapContext ctx{scenario, resources};
  // A map without landmarks is allowed: the Visual GPS then stays searching (its report says why).
  LandmarkMap map = (*chosen.source)(chosen.value, chosen.where, ctx);
  resources.put(std::make_shared<const LandmarkMap>(std::move(map)));
}

}  // namespace vtb::localization
