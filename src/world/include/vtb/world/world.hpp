#pragma once
// The top-level world: ground, objects, ground-truth catalogue and the ray-cast scene, built from a
// WorldOptions and a random stream. Same config + same seed ⇒ identical world.

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "vtb/core/random.hpp"
#include "vtb/world/content.hpp"
#include "vtb/world/dem.hpp"
#include "vtb/world/forest.hpp"
#include "vtb/world/mars.hpp"
#include "vtb/world/scene.hpp"

namespace vtb::world {

enum class TerrainGenerator { flat, mars, forest, dem };

[[nodiscard]] std::string_view to_string(TerrainGenerator generator);
/// "flat" | "mars" | "forest" | "dem"; throws vtb::InputError with a suggestion otherwise.
[[nodiscard]] TerrainGenerator parse_terrain_generator(std::string_view name);

struct FlatOptions {
  double size_x_m = 50.0;     // extent along x, centred on the origin
  double size_y_m = 50.0;     // extent along y
  double resolution_m = 0.5;  // grid spacing
  double height_m = 0.0;      // ground height
  Material ground{"ground", 0.25, 0.30};
  void validate() const;
};

struct WorldOptions {
  TerrainGenerator generator = TerrainGenerator::mars;  // which of the blocks below is used
  FlatOptions flat{};
  MarsTerrainOptions mars{};
  ForestOptions forest{};
  DemOptions dem{};
  SceneOptions scene{};
  std::optional<Sun> sun;  // the scenario's one sun (world.sun); none: each sensor's own parameters

  /// Validates the selected generator's block and the scene config.
  void validate() const;
};

struct WorldSummary {
  TerrainGenerator generator = TerrainGenerator::mars;
  std::size_t nx = 0;
  std::size_t ny = 0;
  std::size_t landmarks = 0;
  std::size_t rocks = 0;
  std::size_t craters = 0;
  std::size_t hills = 0;
  std::size_t trees = 0;
  std::size_t clutter = 0;
  std::size_t triangles = 0;  // terrain + object triangles in the scene
  double generate_s = 0.0;    // terrain and objects
  double scene_s = 0.0;       // Embree build
  double total_s = 0.0;
  std::optional<MarsSummary> mars;
  std::optional<ForestSummary> forest;
  std::optional<DemSummary> dem;
};

class World {
 public:
  /// Builds a world (validates the config). `rng` is the world's stream, e.g.
  /// RandomStream(derive_seed(scenario_seed, "world")); only forks of it are used.
  [[nodiscard]] static World build(const WorldOptions& config, const RandomStream& rng);
  /// Wraps already generated content (tests, importers).
  World(WorldContent content, const SceneOptions& scene_options = {});

  [[nodiscard]] const Heightfield& heightfield() const { return content_.heightfield; }
  [[nodiscard]] const MaterialTable& materials() const { return content_.materials; }
  [[nodiscard]] const ObjectSet& objects() const { return content_.objects; }
  [[nodiscard]] const LandmarkCatalogue& catalogue() const { return content_.catalogue; }
  /// The scenario's sun (world.sun), when the world section gives one.
  [[nodiscard]] const std::optional<Sun>& sun() const { return content_.sun; }
  [[nodiscard]] const Scene& scene() const { return *scene_; }
  [[nodiscard]] const WorldSummary& summary() const { return summary_; }
  /// Present for generator "dem".
  [[nodiscard]] const std::optional<Georeference>& georeference() const { return georeference_; }

  [[nodiscard]] double height_at(double x, double y) const { return content_.heightfield.height_at(x, y); }
  [[nodiscard]] Vec3 normal_at(double x, double y) const { return content_.heightfield.normal_at(x, y); }
  [[nodiscard]] bool contains(double x, double y) const { return content_.heightfield.contains(x, y); }
  [[nodiscard]] bool contains(const Vec2& p) const { return contains(p.x(), p.y()); }
  [[nodiscard]] Extents2 extents() const { return content_.heightfield.extents(); }

 private:
  WorldContent content_;
  std::unique_ptr<Scene> scene_;
  WorldSummary summary_;
  std::optional<Georeference> georeference_;
};

}  // namespace vtb::world
