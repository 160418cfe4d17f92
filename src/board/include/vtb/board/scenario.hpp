#pragma once
// Scenario files (YAML): what runs, with which parameters, wired how, for how long, from which
// seed. Parsing keeps the file position of every value so that every error names file:line:col.
//
//   seed: 42
//   duration: 60                 # seconds of sim time
//   components:
//     - name: walk
//       type: util.random_walk
//       params: {sigma: 0.5, rate_hz: 10}
//   connections:
//     - walk.out -> gain.in
//   schedule:                    # runtime parameter changes
//     - at: 30
//       set: {gain.gain: 2.0}

#include <cstdint>
#include <optional>
#include <string>
#include <vector>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "vtb/core/error.hpp"
#include "vtb/core/time.hpp"

namespace vtb {

/// A value from the scenario file (or the command line) with the place it came from.
///
/// Careful with assignment: yaml-cpp's `Node::operator=` (also what a move falls back to) writes
/// through the node it is assigned to instead of re-pointing it, so values must not be shifted
/// around by assignment (std::vector::erase, std::erase_if, sorting): remove_overrides_if keeps
/// the remaining ones by copy construction, which re-points.
struct ScenarioValue {
  YAML::Node node;
  SourceLocation where;
};

struct ComponentSpec {
  std::string name;
  std::string type;
  SourceLocation where;       ///< the component's entry
  SourceLocation type_where;  ///< its `type:` value
  /// Parameters in file order: name, key location, value.
  struct ParamEntry {
    std::string name;
    SourceLocation key_where;
    ScenarioValue value;
  };
  std::vector<ParamEntry> params;
};

struct ConnectionSpec {
  std::string producer;
  std::string output;
  std::string consumer;
  std::string input;
  SourceLocation where;
  [[nodiscard]] std::string to_string() const { return producer + "." + output + " -> " + consumer + "." + input; }
};

/// A parameter change at a sim time (`schedule:`) or at the start (`--set`).
struct ParamAssignment {
  std::string component;
  std::string param;
  ScenarioValue value;
  SourceLocation where;  ///< of the key "component.param"
};

/// A parameter's value, held compactly (a schedule may have millions of them): the value as JSON
/// (as yaml_to_json reads it) and, for a scalar, the text as written, which a string parameter takes
/// as it is (`label: 007` sets "007", not 7).
struct CompactValue {
  nlohmann::json json;
  std::string text;
  bool scalar = false;
};

/// A change of one parameter at a sim time (`schedule:`).
struct ScheduledChange {
  TimeNs at = 0;  ///< from the start of the run
  std::string component;
  std::string param;
  CompactValue value;
  int line = 0;    ///< of the key "component.param" in the scenario file (1-based)
  int column = 0;  ///< (the file is the scenario's path: not repeated in every change)

  [[nodiscard]] SourceLocation where(const std::string& file) const { return SourceLocation{file, line, column}; }
};

struct Scenario {
  std::string path;         ///< file the scenario came from ("<string>" for text)
  std::string text;         ///< the full YAML text (recorded as metadata)
  std::string description;  ///< optional one-line description
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  double realtime_factor = 0.0;  ///< 0 = as fast as possible; 1 = wall clock
  std::vector<ComponentSpec> components;
  std::vector<ConnectionSpec> connections;
  std::vector<ScheduledChange> schedule;
  std::vector<ParamAssignment> overrides;  ///< from --set, applied after the file's params
  /// Sections owned by other modules (world, map, robot, record); null when absent.
  ScenarioValue world;
  ScenarioValue map;  ///< the global landmark map (localization)
  ScenarioValue robot;
  ScenarioValue record;

  [[nodiscard]] const ComponentSpec* find_component(std::string_view name) const;
};

/// Loads a scenario file. Throws InputError (with file:line:col) on any problem.
[[nodiscard]] Scenario load_scenario(const std::string& path);
/// Parses scenario text; `path` is only used in messages.
[[nodiscard]] Scenario parse_scenario(const std::string& text, const std::string& path = "<string>");

/// Adds a `--set name.param=value` override (validated when the board is built).
void add_override(Scenario& scenario, const std::string& assignment);

/// Removes the overrides for which `drop(assignment)` is true, keeping the others in their order
/// and with their values (see ScenarioValue: not by shifting them with assignments).
template <class Drop>
void remove_overrides_if(Scenario& scenario, Drop drop) {
  std::vector<ParamAssignment> kept;
  kept.reserve(scenario.overrides.size());
  for (const ParamAssignment& a : scenario.overrides) {
    if (!drop(a)) kept.push_back(a);
  }
  scenario.overrides.swap(kept);
}

/// The location of a YAML node in `file` (1-based line and column).
[[nodiscard]] SourceLocation location_of(const YAML::Node& node, const std::string& file);

/// A YAML scalar/sequence/map as JSON. Quoted scalars stay strings; plain scalars become
/// numbers or booleans where they read as one.
[[nodiscard]] nlohmann::json yaml_to_json(const YAML::Node& node);
/// A YAML scalar's text as JSON, by the rule of yaml_to_json.
[[nodiscard]] nlohmann::json yaml_scalar_to_json(const std::string& text, bool quoted);

/// A value of the scenario as a CompactValue.
[[nodiscard]] CompactValue compact_value(const YAML::Node& node);

}  // namespace vtb
