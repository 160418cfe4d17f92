#include "vtb/world/world.hpp"

#include <array>

#include "internal.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb::world {

namespace {
constexpr std::array<std::string_view, 4> kGeneratorNames{"flat", "mars", "forest", "dem"};
}

std::string_view to_string(TerrainGenerator generator) {
  return kGeneratorNames.at(static_cast<std::size_t>(generator));
}

TerrainGenerator parse_terrain_generator(std::string_view name) {
  for (std::size_t i = 0; i < kGeneratorNames.size(); ++i) {
    if (kGeneratorNames[i] == name) return static_cast<TerrainGenerator>(i);
  }
  const std::vector<std::string> known(kGeneratorNames.begin(), kGeneratorNames.end());
  throw InputError(fmt::format("unknown terrain generator '{}'", name), std::nullopt, suggestion_for(name, known));
}

void FlatOptions::validate() const {
  detail::require(detail::finite_positive(resolution_m), "flat.resolution_m", resolution_m, "> 0");
  detail::require(detail::finite_positive(size_x_m) && size_x_m >= 2.0 * resolution_m, "flat.size_x_m", size_x_m,
                  ">= 2 * resolution_m");
  detail::require(detail::finite_positive(size_y_m) && size_y_m >= 2.0 * resolution_m, "flat.size_y_m", size_y_m,
                  ">= 2 * resolution_m");
  detail::require((size_x_m / resolution_m + 1.0) * (size_y_m / resolution_m + 1.0) <= 64e6, "flat grid nodes",
                  (size_x_m / resolution_m + 1.0) * (size_y_m / resolution_m + 1.0), "<= 64e6");
  detail::require(std::isfinite(height_m), "flat.height_m", height_m, "finite");
  try {
    ground.validate();
  } catch (const InputError& e) {
    throw InputError("flat: " + e.message(), e.where(), e.suggestion());
  }
}

void WorldOptions::validate() const {
  if (sun && (!(std::abs(sun->azimuth_rad) <= 2.0 * M_PI) || !(std::abs(sun->elevation_rad) <= 0.5 * M_PI))) {
    throw InputError(fmt::format("world.sun: azimuth_rad must lie in [-2 pi, 2 pi] and elevation_rad in [-pi/2, pi/2] "
                                 "(got {} and {})",
                                 sun->azimuth_rad, sun->elevation_rad));
  }
  switch (generator) {
    case TerrainGenerator::flat: flat.validate(); break;
    case TerrainGenerator::mars: mars.validate(); break;
    case TerrainGenerator::forest: forest.validate(); break;
    case TerrainGenerator::dem: dem.validate(); break;
  }
  scene.validate();
}

namespace {
void count_landmarks(const LandmarkCatalogue& catalogue, WorldSummary& s) {
  s.landmarks = catalogue.size();
  s.rocks = catalogue.count(ObjectClass::rock);
  s.craters = catalogue.count(ObjectClass::crater);
  s.hills = catalogue.count(ObjectClass::hill);
  s.trees = catalogue.count(ObjectClass::tree);
  s.clutter = catalogue.count(ObjectClass::clutter);
}
}  // namespace

World::World(WorldContent content, const SceneOptions& scene_options) : content_(std::move(content)) {
  const detail::Stopwatch watch;
  scene_ = std::make_unique<Scene>(content_.heightfield, content_.objects, content_.materials, scene_options);
  summary_.scene_s = watch.seconds();
  summary_.nx = content_.heightfield.nx();
  summary_.ny = content_.heightfield.ny();
  summary_.triangles = scene_->summary().terrain_triangles + scene_->summary().object_triangles;
  count_landmarks(content_.catalogue, summary_);
  summary_.total_s = summary_.scene_s;
}

World World::build(const WorldOptions& config, const RandomStream& rng) {
  config.validate();
  const detail::Stopwatch watch;
  WorldContent content;
  std::optional<MarsSummary> mars;
  std::optional<ForestSummary> forest;
  std::optional<DemSummary> dem_summary;
  std::optional<Georeference> georeference;
  switch (config.generator) {
    case TerrainGenerator::flat: {
      const FlatOptions& f = config.flat;
      const auto nx = static_cast<std::size_t>(std::llround(f.size_x_m / f.resolution_m)) + 1;
      const auto ny = static_cast<std::size_t>(std::llround(f.size_y_m / f.resolution_m)) + 1;
      const double w = f.resolution_m * static_cast<double>(nx - 1);
      const double h = f.resolution_m * static_cast<double>(ny - 1);
      content.heightfield =
          Heightfield(-0.5 * w, -0.5 * h, f.resolution_m, f.resolution_m, nx, ny, static_cast<float>(f.height_m));
      content.materials.add(f.ground);
      break;
    }
    case TerrainGenerator::mars: {
      MarsTerrain t = generate_mars(config.mars, rng.fork("mars"));
      content = std::move(t.content);
      mars = t.summary;
      break;
    }
    case TerrainGenerator::forest: {
      ForestTerrain t = generate_forest(config.forest, rng.fork("forest"));
      content = std::move(t.content);
      forest = t.summary;
      break;
    }
    case TerrainGenerator::dem: {
      Dem d = load_dem(config.dem);
      content.heightfield = std::move(d.heightfield);
      content.materials.add(config.dem.ground);
      dem_summary = d.summary;
      georeference = std::move(d.georeference);
      break;
    }
  }
  const double generate_s = watch.seconds();
  content.sun = config.sun;
  World world(std::move(content), config.scene);
  world.summary_.generator = config.generator;
  world.summary_.generate_s = generate_s;
  world.summary_.total_s = watch.seconds();
  world.summary_.mars = mars;
  world.summary_.forest = forest;
  world.summary_.dem = dem_summary;
  world.georeference_ = std::move(georeference);
  return world;
}

}  // namespace vtb::world
