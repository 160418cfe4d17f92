#pragma once
// The scenario's `world` section: YAML -> WorldOptions, and a small reader for YAML mappings that
// rejects unknown keys (with a "did you mean" suggestion) and places every error at file:line:col.
//
//   world:
//     generator: mars            # flat | mars | forest | dem
//     mars: {size_x_m: 256, resolution_m: 0.25, rocks: {k: 0.06}, craters: {density_per_m2: 2e-3}}
//     scene: {robust: true}
//     clearings:                 # corridors kept free of objects (strip roads, a rover's lane)
//       - {from: [-90, -80], to: [90, -80], width_m: 5}
//
// Every block and field of WorldOptions (world.hpp, mars.hpp, forest.hpp, dem.hpp, scene.hpp) can be
// set under the same name; absent fields keep their documented defaults. Relative DEM paths are
// resolved against the scenario file's folder.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/world/world.hpp"

namespace vtb::world {

/// Reads one YAML mapping field by field. Every key asked for (present or not) becomes "known";
/// finish() rejects the keys nobody asked for. Values that do not convert throw InputError at the value.
class YamlMap {
 public:
  /// `path` names the mapping in messages ("world.mars"). Throws InputError unless `node` is a map
  /// (a null node reads as an empty map).
  YamlMap(YAML::Node node, std::string file, std::string path);

  [[nodiscard]] bool has(const std::string& key);
  /// The raw value (undefined when absent); marks the key known.
  [[nodiscard]] YAML::Node node(const std::string& key);
  /// Sets `value` when the key is present (the value keeps its default otherwise).
  void get(const std::string& key, double& value);
  void get(const std::string& key, int& value);
  void get(const std::string& key, long& value);
  void get(const std::string& key, std::size_t& value);
  void get(const std::string& key, bool& value);
  void get(const std::string& key, std::string& value);
  /// A sub-mapping (an empty one when absent).
  [[nodiscard]] YamlMap map(const std::string& key);
  /// Throws InputError for a key that was never asked for.
  void finish() const;

  [[nodiscard]] SourceLocation where() const;
  [[nodiscard]] SourceLocation where(const std::string& key) const;
  [[nodiscard]] const std::string& file() const { return file_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  [[noreturn]] void fail(const std::string& key, const std::string& message, std::string suggestion = {}) const;

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
  std::vector<std::string> known_;
};

/// The location of a YAML node in `file` (1-based; 0 when the node has no mark).
[[nodiscard]] SourceLocation yaml_location(const YAML::Node& node, const std::string& file);
/// Reads [x, y] (a two-number sequence) or {x: .., y: ..}.
[[nodiscard]] Vec2 yaml_vec2(const YAML::Node& node, const std::string& file, const std::string& what);

/// A corridor kept free of objects: objects whose centre lies within width_m / 2 of the segment
/// are removed from the scene and the catalogue (the terrain, craters and hills stay).
struct Clearing {
  Vec2 from = Vec2::Zero();
  Vec2 to = Vec2::Zero();
  double width_m = 4.0;  // full width of the corridor
  SourceLocation where;  // the entry in the scenario
};

struct WorldSection {
  WorldOptions config;
  std::vector<Clearing> clearings;
};

/// Parses a `world` section (throws InputError at the offending key or value). `base_dir` resolves
/// relative DEM paths.
[[nodiscard]] WorldSection parse_world_section(const YAML::Node& section, const std::string& file,
                                               const std::filesystem::path& base_dir = {});

/// Builds the world of a parsed section with the stream RandomStream(derive_seed(seed, "world")).
/// Config and DEM errors are rethrown located at the YAML value they concern (`section` and `file`
/// are used for that). Same section + same seed => identical world.
[[nodiscard]] World build_world(const WorldSection& spec, std::uint64_t scenario_seed, const YAML::Node& section,
                                const std::string& file);

/// Removes the objects inside the clearings from `content` (meshes are re-made from their shapes).
/// Returns the number of objects removed.
std::size_t apply_clearings(const std::vector<Clearing>& clearings, WorldContent& content);

}  // namespace vtb::world
