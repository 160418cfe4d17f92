#include "vtb/board/scenario.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <exception>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unordered_set>

#include "vtb/board/yaml_input.hpp"
#include "vtb/core/excerpt.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb {
namespace {

const std::vector<std::string> kTopLevelKeys{"seed",      "duration",   "description", "realtime_factor", "components",
                                             "connections", "schedule", "world",       "map",             "robot",
                                             "record"};
const std::vector<std::string> kComponentKeys{"name", "type", "params"};

struct Parser {
  const std::string& file;

  SourceLocation at(const YAML::Node& node) const { return location_of(node, file); }

  [[noreturn]] void fail(const YAML::Node& node, const std::string& message, std::string suggestion = {}) const {
    throw InputError(message, at(node), std::move(suggestion));
  }

  void check_keys(const YAML::Node& map, const std::vector<std::string>& allowed, std::string_view what) const {
    for (auto it = map.begin(); it != map.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      bool known = false;
      for (const auto& k : allowed) known = known || k == key;
      if (!known) fail(it->first, fmt::format("unknown key {} in {}", quote_excerpt(key), what), suggestion_for(key, allowed));
    }
  }

  double number(const YAML::Node& node, std::string_view what) const {
    if (!node.IsScalar()) fail(node, fmt::format("'{}' must be a number", what));
    const nlohmann::json j = yaml_to_json(node);
    if (!j.is_number()) fail(node, fmt::format("'{}' must be a number, got {}", what, quote_excerpt(node.Scalar())));
    return j.get<double>();
  }

  std::string string(const YAML::Node& node, std::string_view what) const {
    if (!node.IsScalar()) fail(node, fmt::format("'{}' must be a string", what));
    return node.Scalar();
  }

  // The same for nodes read from the event stream (the schedule's entries).
  SourceLocation at(const YamlLite& node) const { return SourceLocation{file, node.line, node.column}; }
  [[noreturn]] void fail(const YamlLite& node, const std::string& message, std::string suggestion = {}) const {
    throw InputError(message, at(node), std::move(suggestion));
  }

  void require_map(const YAML::Node& node, std::string_view what) const {
    if (!node.IsMap()) fail(node, fmt::format("{} must be a mapping (key: value)", what));
  }
  void require_sequence(const YAML::Node& node, std::string_view what) const {
    if (!node.IsSequence()) fail(node, fmt::format("{} must be a list (entries starting with '-')", what));
  }
};

bool valid_name(const std::string& name) {
  if (name.empty()) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

std::string trim(std::string_view s) {
  std::size_t b = 0;
  std::size_t e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

/// Splits "component.port" at the first dot.
bool split_endpoint(const std::string& text, std::string& component, std::string& port) {
  const auto dot = text.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == text.size()) return false;
  component = text.substr(0, dot);
  port = text.substr(dot + 1);
  return valid_name(component) && !port.empty();
}

}  // namespace

SourceLocation location_of(const YAML::Node& node, const std::string& file) {
  const YAML::Mark mark = node.Mark();
  if (mark.is_null()) return SourceLocation{file, 0, 0};
  return SourceLocation{file, mark.line + 1, mark.column + 1};
}

namespace {

nlohmann::json lite_to_json(const YamlLite& node) {
  switch (node.kind) {
    case YamlLite::Kind::kNull:
      return nullptr;
    case YamlLite::Kind::kScalar:
      return yaml_scalar_to_json(node.scalar, node.quoted);
    case YamlLite::Kind::kSequence: {
      nlohmann::json array = nlohmann::json::array();
      for (const auto& item : node.items) array.push_back(lite_to_json(item));
      return array;
    }
    case YamlLite::Kind::kMap: {
      nlohmann::json object = nlohmann::json::object();
      for (std::size_t i = 0; i + 1 < node.items.size(); i += 2) object[node.items[i].scalar] = lite_to_json(node.items[i + 1]);
      return object;
    }
  }
  return nullptr;
}

CompactValue compact_value(const YamlLite& node) {
  CompactValue v;
  v.json = lite_to_json(node);
  v.scalar = node.is_scalar();
  if (v.scalar) v.text = node.scalar;
  return v;
}

}  // namespace

nlohmann::json yaml_to_json(const YAML::Node& node) { return lite_to_json(to_lite(node)); }

nlohmann::json yaml_scalar_to_json(const std::string& s, bool quoted) {
  if (quoted) return s;  // always a string
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  if (s == "null" || s == "~") return nullptr;
  // No number is written with more than a few hundred characters (a double's exact decimal
  // expansion has at most ~770 digits); reading a 5 MB token as one would take seconds.
  if (s.size() > 1000) return s;
  // Integer?
  {
    std::size_t used = 0;
    try {
      const long long v = std::stoll(s, &used, 10);
      if (used == s.size()) return static_cast<std::int64_t>(v);
    } catch (const std::exception&) {
    }
  }
  // Floating point (also .inf / .nan as YAML spells them)?
  if (s == ".inf" || s == "+.inf") return std::numeric_limits<double>::infinity();
  if (s == "-.inf") return -std::numeric_limits<double>::infinity();
  if (s == ".nan") return std::numeric_limits<double>::quiet_NaN();
  {
    std::size_t used = 0;
    try {
      const double v = std::stod(s, &used);
      if (used == s.size() && !s.empty() && (std::isdigit(static_cast<unsigned char>(s.back())) || s.back() == '.')) {
        return v;
      }
    } catch (const std::exception&) {
    }
  }
  return s;
}

CompactValue compact_value(const YAML::Node& node) { return compact_value(to_lite(node)); }

const ComponentSpec* Scenario::find_component(std::string_view name) const {
  for (const auto& c : components) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

namespace {

/// Times in a scenario (duration, schedule times) in seconds: sim time is int64 nanoseconds
/// (about 292 years from the start), and a replay may start at a Unix time in ns (~1.8e18), so a
/// scenario's times stay below 1e9 s (about 31.7 years).
constexpr double kMaxScenarioSeconds = 1e9;

/// seed, duration, description and realtime_factor.
void parse_run_settings(const Parser& p, const YAML::Node& root, Scenario& scenario) {
  if (const auto seed = root["seed"]) {
    const nlohmann::json j = yaml_to_json(seed);
    if (!j.is_number_integer() || j.get<std::int64_t>() < 0) {
      p.fail(seed, fmt::format("'seed' must be a non-negative integer, got {}",
                               seed.IsScalar() ? quote_excerpt(seed.Scalar()) : std::string("a non-scalar")));
    }
    scenario.seed = j.get<std::uint64_t>();
  }
  if (const auto duration = root["duration"]) {
    scenario.duration_s = p.number(duration, "duration");
    if (!(scenario.duration_s > 0.0) || !std::isfinite(scenario.duration_s)) {
      p.fail(duration, fmt::format("'duration' must be a positive number of seconds, got {}", quote_excerpt(duration.Scalar())));
    }
    if (scenario.duration_s > kMaxScenarioSeconds) {
      p.fail(duration, fmt::format("'duration' must be at most {:g} s (about 31 years of sim time), got {}",
                                   kMaxScenarioSeconds, quote_excerpt(duration.Scalar())),
             "sim time is counted in int64 nanoseconds");
    }
  } else {
    throw InputError("the scenario has no 'duration' (seconds of sim time to run)", SourceLocation{p.file, 1, 1},
                     "add e.g. 'duration: 60'");
  }
  if (const auto d = root["description"]) scenario.description = p.string(d, "description");
  if (const auto rt = root["realtime_factor"]) {
    scenario.realtime_factor = p.number(rt, "realtime_factor");
    if (scenario.realtime_factor < 0.0 || !std::isfinite(scenario.realtime_factor)) {
      p.fail(rt, "'realtime_factor' must be >= 0 (0 = as fast as possible, 1 = wall clock)");
    }
  }
}

/// One entry of 'components' (its name must not be in `taken`, the names of the earlier ones).
ComponentSpec parse_component(const Parser& p, const YAML::Node& entry, std::unordered_set<std::string>& taken) {
  p.require_map(entry, "a component entry");
  p.check_keys(entry, kComponentKeys, "a component entry");
  ComponentSpec spec;
  spec.where = p.at(entry);
  if (!entry["name"]) p.fail(entry, "component entry without 'name'");
  if (!entry["type"]) p.fail(entry, "component entry without 'type'");
  spec.name = p.string(entry["name"], "name");
  if (!valid_name(spec.name)) {
    p.fail(entry["name"],
           fmt::format("component name {} may only contain letters, digits, '_' and '-'", quote_excerpt(spec.name)));
  }
  if (spec.name == "board") p.fail(entry["name"], "the component name 'board' is reserved for the board's own events");
  if (!taken.insert(spec.name).second) {
    p.fail(entry["name"], fmt::format("a component named '{}' exists already", spec.name),
           "component names must be unique");
  }
  spec.type = p.string(entry["type"], "type");
  spec.type_where = p.at(entry["type"]);
  if (const auto params = entry["params"]) {
    if (!params.IsNull()) {
      p.require_map(params, "'params'");
      for (auto it = params.begin(); it != params.end(); ++it) {
        spec.params.push_back(ComponentSpec::ParamEntry{it->first.as<std::string>(), p.at(it->first),
                                                        ScenarioValue{it->second, p.at(it->second)}});
      }
    }
  }
  return spec;
}

void parse_components(const Parser& p, const YAML::Node& root, Scenario& scenario) {
  const auto components = root["components"];
  if (!components) throw InputError("the scenario has no 'components' list", SourceLocation{p.file, 1, 1});
  p.require_sequence(components, "'components'");
  std::unordered_set<std::string> taken;
  for (const auto& entry : components) scenario.components.push_back(parse_component(p, entry, taken));
}

/// One entry of 'connections': "producer.port -> consumer.port".
ConnectionSpec parse_connection(const Parser& p, const YAML::Node& entry) {
  const std::string line = p.string(entry, "connection");
  const auto arrow = line.find("->");
  ConnectionSpec c;
  c.where = p.at(entry);
  if (arrow == std::string::npos) {
    p.fail(entry, fmt::format("connection {} must read 'producer.port -> consumer.port'", quote_excerpt(line)));
  }
  const std::string from = trim(std::string_view(line).substr(0, arrow));
  const std::string to = trim(std::string_view(line).substr(arrow + 2));
  if (!split_endpoint(from, c.producer, c.output)) {
    p.fail(entry, fmt::format("{} is not a port name of the form component.port", quote_excerpt(from)));
  }
  if (!split_endpoint(to, c.consumer, c.input)) {
    p.fail(entry, fmt::format("{} is not a port name of the form component.port", quote_excerpt(to)));
  }
  return c;
}

void parse_connections(const Parser& p, const YAML::Node& root, Scenario& scenario) {
  const auto connections = root["connections"];
  if (!connections || connections.IsNull()) return;
  p.require_sequence(connections, "'connections'");
  for (const auto& entry : connections) scenario.connections.push_back(parse_connection(p, entry));
}

/// One entry of 'schedule' ({at: seconds, set: {component.param: value, ...}}): a change per
/// assignment. Entries come from the event stream (load_yaml_streaming), or from the tree as
/// YamlLite where the list stayed in it: one reading either way.
void parse_schedule_entry(const Parser& p, const YamlLite& entry, std::vector<ScheduledChange>& schedule) {
  if (!entry.is_map()) p.fail(entry, "a schedule entry must be a mapping (key: value)");
  static const std::vector<std::string> kEntryKeys{"at", "set"};
  for (std::size_t i = 0; i + 1 < entry.items.size(); i += 2) {
    const std::string& key = entry.items[i].scalar;
    if (std::find(kEntryKeys.begin(), kEntryKeys.end(), key) == kEntryKeys.end()) {
      p.fail(entry.items[i], fmt::format("unknown key {} in a schedule entry", quote_excerpt(key)),
             suggestion_for(key, kEntryKeys));
    }
  }
  const YamlLite* at_node = entry.find("at");
  const YamlLite* set = entry.find("set");
  if (at_node == nullptr || set == nullptr) p.fail(entry, "a schedule entry needs 'at' (seconds) and 'set'");
  if (!at_node->is_scalar()) p.fail(*at_node, "'at' must be a number");
  const nlohmann::json at_json = yaml_scalar_to_json(at_node->scalar, at_node->quoted);
  if (!at_json.is_number()) p.fail(*at_node, fmt::format("'at' must be a number, got {}", quote_excerpt(at_node->scalar)));
  const double at = at_json.get<double>();
  if (at < 0.0 || !std::isfinite(at)) p.fail(*at_node, "'at' must be a time >= 0 in seconds");
  if (at > kMaxScenarioSeconds) {
    p.fail(*at_node, fmt::format("'at' must be at most {:g} s (about 31 years of sim time)", kMaxScenarioSeconds),
           "sim time is counted in int64 nanoseconds");
  }
  if (!set->is_map()) p.fail(*set, "'set' must be a mapping (key: value)");
  for (std::size_t i = 0; i + 1 < set->items.size(); i += 2) {
    const YamlLite& key = set->items[i];
    const YamlLite& value = set->items[i + 1];
    ScheduledChange change;
    change.at = seconds_to_ns(at);
    if (!split_endpoint(key.scalar, change.component, change.param)) {
      p.fail(key, fmt::format("{} must name a parameter as component.parameter", quote_excerpt(key.scalar)));
    }
    change.value = compact_value(value);
    change.line = key.line;
    change.column = key.column;
    schedule.push_back(std::move(change));
  }
}

/// 'schedule' where it stayed in the tree (see parse_scenario).
void parse_schedule(const Parser& p, const YAML::Node& root, Scenario& scenario) {
  const auto schedule = root["schedule"];
  if (!schedule || schedule.IsNull()) return;
  p.require_sequence(schedule, "'schedule'");
  for (const auto& entry : schedule) parse_schedule_entry(p, to_lite(entry), scenario.schedule);
}

/// The sections other modules parse (world, map, robot, record), kept as YAML with their place.
void keep_module_sections(const Parser& p, const YAML::Node& root, Scenario& scenario) {
  for (const char* section : {"world", "map", "robot", "record"}) {
    if (const auto node = root[section]) {
      ScenarioValue v{node, p.at(node)};
      if (std::string_view(section) == "world") scenario.world = v;
      if (std::string_view(section) == "map") scenario.map = v;
      if (std::string_view(section) == "robot") scenario.robot = v;
      if (std::string_view(section) == "record") scenario.record = v;
    }
  }
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& path) {
  Scenario scenario;
  scenario.path = path;
  scenario.text = text;
  const Parser p{path};
  // The schedule may hold millions of entries: they are read from the event stream as they are
  // parsed, and the tree holds the rest (checked: unique keys, bounded aliases and depth). An error
  // in an entry is reported where the schedule is checked, after the sections before it.
  std::exception_ptr schedule_error;
  StreamedYaml loaded = load_yaml_streaming(text, path, "schedule", [&](const YamlLite& entry) {
    if (schedule_error) return;
    try {
      parse_schedule_entry(p, entry, scenario.schedule);
    } catch (const InputError&) {
      schedule_error = std::current_exception();
    }
  });
  if (!loaded.streamed) {  // the schedule is in the tree (an anchor in it, a flow-style file): read it there
    scenario.schedule.clear();
    schedule_error = nullptr;
  }
  const YAML::Node root = std::move(loaded.root);
  if (!root.IsDefined() || root.IsNull()) throw InputError("the scenario file is empty", SourceLocation{path, 1, 1});
  p.require_map(root, "the scenario");
  p.check_keys(root, kTopLevelKeys, "the scenario");
  parse_run_settings(p, root, scenario);
  parse_components(p, root, scenario);
  parse_connections(p, root, scenario);
  if (schedule_error) std::rethrow_exception(schedule_error);
  if (!loaded.streamed) parse_schedule(p, root, scenario);
  keep_module_sections(p, root, scenario);
  return scenario;
}

Scenario load_scenario(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError("this is a directory, not a scenario file", SourceLocation{path},
                     "give a scenario file, e.g. scenarios/mars-traverse.yaml");
  }
  // A regular file of at most kMaxTextInputBytes (not /dev/zero, not a FIFO), noted as an input.
  return parse_scenario(read_input_file(path, "scenario file"), path);
}

void add_override(Scenario& scenario, const std::string& assignment) {
  const SourceLocation where{"--set " + assignment};
  const auto eq = assignment.find('=');
  if (eq == std::string::npos) {
    throw InputError("an override must read component.param=value", where, "e.g. --set laser.max_range_m=20");
  }
  ParamAssignment a;
  if (!split_endpoint(trim(std::string_view(assignment).substr(0, eq)), a.component, a.param)) {
    throw InputError("an override must name component.param before '='", where, "e.g. --set laser.max_range_m=20");
  }
  if (a.component == "board") {
    throw InputError("the board has no parameters to set", where,
                     "--set names a component of the scenario: component.param=value");
  }
  const std::string value_text = trim(std::string_view(assignment).substr(eq + 1));
  YAML::Node value;
  try {
    value = load_yaml(value_text.empty() ? std::string("''") : value_text, "--set");
  } catch (const InputError& e) {
    std::string message = "the value is not valid: ";
    message += e.message();
    throw InputError(message, where, e.suggestion());
  }
  a.value = ScenarioValue{value, where};
  a.where = where;
  scenario.overrides.push_back(std::move(a));
}

}  // namespace vtb
