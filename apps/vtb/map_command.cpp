// `vtb map from-world SCENARIO -o MAP`: the "remote sensing" global landmark map of a scenario's
// world, made from its ground-truth catalogue with configurable map errors (map_from_world.hpp).

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "commands.hpp"
#include "geodetic_mapping.hpp"
#include "modules.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/map_from_world.hpp"
#include "vtb/localization/map_section.hpp"
#include "vtb/world/world.hpp"

namespace vtb::app {

namespace {

struct MapFromWorldFlags {
  std::string scenario;
  std::string output;
  std::vector<std::string> sigma_m;     // VALUE or CLASS=VALUE, in order
  std::vector<std::string> min_size_m;  // VALUE or CLASS=VALUE, in order
  std::optional<double> omission;
  std::optional<double> commission;
  std::optional<double> size_error;
  std::optional<double> confusion;
  std::optional<std::string> classes;   // comma-separated
  std::optional<std::uint64_t> seed;
  std::optional<std::uint64_t> world_seed;
  std::vector<std::string> sets;
};

// The YAML mapping {a: {b: value}} for the dotted key "a.b".
YAML::Node nested(const std::string& dotted, const YAML::Node& value) {
  const auto dot = dotted.find('.');
  YAML::Node node(YAML::NodeType::Map);
  if (dot == std::string::npos) {
    node[dotted] = value;
  } else {
    node[dotted.substr(0, dot)] = nested(dotted.substr(dot + 1), value);
  }
  return node;
}

// "0.7" sets the default for every class (and drops per-class values); "rock=1.0" sets one class.
void apply_per_class(const std::vector<std::string>& values, const std::string& option, double& all,
                     std::map<std::string, double>& per_class) {
  for (const auto& v : values) {
    const auto eq = v.find('=');
    const std::string number = eq == std::string::npos ? v : v.substr(eq + 1);
    double x = 0.0;
    try {
      std::size_t used = 0;
      x = std::stod(number, &used);
      if (used != number.size()) throw std::invalid_argument("trailing text");
    } catch (const std::exception&) {
      throw InputError(fmt::format("{} {}: '{}' is not a number", option, v, number), std::nullopt,
                       fmt::format("e.g. {} 0.5 or {} rock=1.0", option, option));
    }
    if (eq == std::string::npos) {
      all = x;
      per_class.clear();
    } else {
      per_class[v.substr(0, eq)] = x;
    }
  }
}

std::string summary_table(const localization::MapFromWorldSummary& s) {
  std::string text = fmt::format("{:<10} {:>9} {:>10} {:>8} {:>8} {:>11} {:>7} {:>8} {:>12}\n", "class", "in world",
                                 "too small", "omitted", "mapped", "relabelled", "false", "in map", "pos. RMS [m]");
  for (const auto& c : s.classes) {
    text += fmt::format("{:<10} {:>9} {:>10} {:>8} {:>8} {:>11} {:>7} {:>8} {:>12.3f}\n", c.class_name, c.in_world,
                        c.too_small, c.omitted, c.mapped, c.relabelled, c.false_added, c.in_map, c.position_rms_m);
  }
  return text;
}

void run_map_from_world(const MapFromWorldFlags& o) {
  const std::filesystem::path output(o.output);
  {
    std::string ext = output.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext != ".csv" && ext != ".geojson" && ext != ".json") {
      throw InputError(fmt::format("unknown landmark map extension '{}'", ext), SourceLocation{o.output},
                       "use .csv, .geojson or .json");
    }
  }
  Scenario scenario = load_scenario(o.scenario);
  make_output_file_parents(output, "landmark map");
  if (o.world_seed) scenario.seed = *o.world_seed;
  if (!scenario.world.node.IsDefined() || scenario.world.node.IsNull()) {
    throw InputError("the scenario has no 'world' section to make a map of", SourceLocation{scenario.path});
  }

  // 1. The scenario's `map: from_world:` block, if any, as `vtb run` reads it.
  const localization::MapFromWorldSection section =
      localization::read_from_world_section(scenario).value_or(localization::MapFromWorldSection{});
  localization::MapFromWorldOptions config = section.config;
  bool seed_given = section.seed_given;
  // 2. --set map.<field>=value (in order) and world.<field>=value (for the world section).
  for (const auto& s : o.sets) {
    Scenario scratch;
    add_override(scratch, s);
    const ParamAssignment& a = scratch.overrides.front();
    if (a.component == "world") {
      scenario.overrides.push_back(a);
    } else if (a.component == "map") {
      const std::string param = a.param.rfind("from_world.", 0) == 0 ? a.param.substr(11) : a.param;
      localization::read_map_from_world_options(nested(param, a.value.node), a.where.file, "map.from_world", config);
      seed_given = seed_given || param == "seed";
    } else {
      throw InputError(fmt::format("`vtb map from-world` takes map.<field> and world.<field> overrides, not '{}.{}'",
                                   a.component, a.param),
                       a.where, "e.g. --set map.omission_rate=0.1 or --set world.forest.mean_spacing_m=3");
    }
  }
  // 3. The dedicated options.
  apply_per_class(o.sigma_m, "--sigma-m", config.sigma_m, config.sigma_m_per_class);
  apply_per_class(o.min_size_m, "--min-size-m", config.min_size_m, config.min_size_m_per_class);
  if (o.omission) config.omission_rate = *o.omission;
  if (o.commission) config.commission_rate = *o.commission;
  if (o.size_error) config.size_error = *o.size_error;
  if (o.confusion) config.confusion_rate = *o.confusion;
  if (o.classes) {
    config.classes.clear();
    std::size_t begin = 0;
    for (;;) {
      const auto comma = o.classes->find(',', begin);
      std::string name = o.classes->substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
      if (!name.empty()) config.classes.push_back(name);
      if (comma == std::string::npos) break;
      begin = comma + 1;
    }
  }
  if (o.seed) {
    config.seed = *o.seed;
    seed_given = true;
  }
  if (!seed_given) config.seed = derive_seed(scenario.seed, "map.from_world");
  try {
    config.validate();
  } catch (const InputError& e) {
    throw InputError(e.message() + " (from the command line options)", std::nullopt, e.suggestion());
  }

  // The world, exactly as `vtb run` builds it.
  const Registry registry = full_registry();
  const SectionHandler* handler = registry.find_section("world");
  if (handler == nullptr) throw InputError("this build of vtb has no module for the 'world' section");
  Resources resources;
  const auto t0 = std::chrono::steady_clock::now();
  (*handler)(scenario.world, scenario, resources);
  if (!scenario.overrides.empty()) {
    const auto& a = scenario.overrides.front();
    throw InputError(fmt::format("the override '{}.{}' was not used", a.component, a.param), a.where);
  }
  const auto* w = resources.find<const world::World>();
  if (w == nullptr) throw RuntimeError("the world section produced no world");
  const localization::MapFromWorldResult result = localization::map_from_world(*w, config);
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (result.map.empty()) {
    std::string classes;
    for (const auto& c : config.classes) classes += (classes.empty() ? "" : ", ") + c;
    throw InputError(fmt::format("the map would be empty: the world has no detectable landmarks of the classes {}",
                                 classes),
                     SourceLocation{scenario.path}, "check classes, min_size_m and omission_rate");
  }
  result.map.write(output, geojson_mapping(scenario, *w));
  fmt::print("{}", summary_table(result.summary));
  fmt::print("{}: {} landmarks ({} false) over {:.0f} m^2, world seed {}, map seed {}, in {:.2f} s -> {}\n",
             scenario.path, result.summary.landmarks, result.summary.false_landmarks, result.summary.area_m2,
             scenario.seed, config.seed, build_s, o.output);
}

}  // namespace

void add_map_command(CLI::App& app) {
  CLI::App* map = app.add_subcommand("map", "make global landmark maps");
  map->require_subcommand(1);
  auto o = std::make_shared<MapFromWorldFlags>();
  CLI::App* cmd = map->add_subcommand(
      "from-world",
      "make the \"remote sensing\" landmark map of a scenario's world: its ground-truth catalogue with the "
      "errors of an orbital / aerial map (position noise, missed and false landmarks, size error, minimum "
      "detectable size, class confusion)");
  cmd->footer(
      "Settings are taken, in this order, from the scenario's `map: from_world: {...}` block (keys: classes, "
      "sigma_m, sigma_m_per_class, omission_rate, commission_rate, size_error, min_size_m, min_size_m_per_class, "
      "confusion_rate, seed), then --set map.<key>=value, then the options above. Defaults: trees, rocks, "
      "craters and hills; sigma 0.5 m; no omission, commission, size error or confusion; rocks under 1 m "
      "left out; map seed derived from the scenario seed.\n"
      "Example: vtb map from-world scenarios/forest.yaml -o trees.csv --sigma-m 0.5 --omission 0.05 "
      "--commission 0.02");
  cmd->add_option("SCENARIO", o->scenario, "scenario file (YAML) with a 'world' section")->required();
  cmd->add_option("-o,--output", o->output, "output map file: .csv, .geojson or .json (folders created)")->required();
  cmd->add_option("--sigma-m", o->sigma_m,
                  "position noise, 1-sigma per axis [m]: VALUE for every class or CLASS=VALUE (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--omission", o->omission, "probability that a landmark is missing from the map [0, 1]");
  cmd->add_option("--commission", o->commission, "share of map entries that are false landmarks [0, 0.9]");
  cmd->add_option("--size-error", o->size_error, "relative 1-sigma error of diameter and height (0.1 = 10 %)");
  cmd->add_option("--min-size-m", o->min_size_m,
                  "smallest diameter in the map [m]: VALUE for every class or CLASS=VALUE (repeatable)")
      ->allow_extra_args(false);
  cmd->add_option("--confusion", o->confusion, "probability that a landmark is mapped as another class [0, 1]");
  cmd->add_option("--classes", o->classes, "classes in the map, comma-separated (e.g. tree,rock)");
  add_seed_option(*cmd, o->seed, "seed of the map errors (default: derived from the scenario seed)");
  add_seed_option(*cmd, o->world_seed, "override the scenario's seed (a different world)", "--world-seed");
  cmd->add_option("--set", o->sets,
                  "override a field: map.<key>=value (see below) or world.<field>=value (repeatable)")
      ->allow_extra_args(false)
      ->take_all();
  cmd->callback([o] { run_map_from_world(*o); });
}

}  // namespace vtb::app
