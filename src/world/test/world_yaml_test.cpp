// The `world` section: YAML -> WorldOptions, located errors, clearings.

#include "vtb/world/world_yaml.hpp"

#include <gtest/gtest.h>

namespace vtb::world {
namespace {

WorldSection parse(const std::string& yaml) {
  const YAML::Node root = YAML::Load(yaml);
  return parse_world_section(root["world"], "w.yaml");
}

TEST(WorldYaml, ReadsNestedBlocksAndKeepsDefaults) {
  const WorldSection s = parse(R"(world:
  generator: mars
  mars:
    size_x_m: 64
    resolution_m: 0.5
    rocks: {k: 0.1}
    craters: {density_per_m2: 0.001}
  scene: {robust: false}
)");
  EXPECT_EQ(s.config.generator, TerrainGenerator::mars);
  EXPECT_DOUBLE_EQ(s.config.mars.size_x_m, 64.0);
  EXPECT_DOUBLE_EQ(s.config.mars.size_y_m, MarsTerrainOptions{}.size_y_m);
  EXPECT_DOUBLE_EQ(s.config.mars.rocks.k, 0.1);
  EXPECT_DOUBLE_EQ(s.config.mars.craters.density_per_m2, 0.001);
  EXPECT_FALSE(s.config.scene.robust);
}

TEST(WorldYaml, UnknownKeyIsLocatedWithASuggestion) {
  try {
    parse("world:\n  generator: mars\n  mars:\n    rocks: {kk: 0.1}\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where()->line, 4);
    EXPECT_NE(std::string(e.what()).find("did you mean 'k'?"), std::string::npos) << e.what();
  }
}

TEST(WorldYaml, InvalidValuesAreLocatedAtTheField) {
  try {
    parse("world:\n  generator: forest\n  forest:\n    size_x_m: 50\n    jitter: 0.9\n");
    FAIL();
  } catch (const InputError& e) {
    ASSERT_TRUE(e.where().has_value());
    EXPECT_EQ(e.where()->line, 5) << e.what();
  }
  try {
    parse("world:\n  generator: marz\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where()->line, 2);
    EXPECT_NE(std::string(e.what()).find("did you mean 'mars'?"), std::string::npos) << e.what();
  }
  try {
    parse("world:\n  generator: flat\n  flat: {size_x_m: abc}\n");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where()->line, 3);
    EXPECT_NE(std::string(e.what()).find("must be a number"), std::string::npos) << e.what();
  }
}

TEST(WorldYaml, ClearingsRemoveObjectsAndTheirLandmarks) {
  const std::string yaml = R"(world:
  generator: forest
  forest: {size_x_m: 40, size_y_m: 40, resolution_m: 0.5, clutter_density_per_m2: 0.05}
  clearings:
    - {from: [-20, 0], to: [20, 0], width_m: 6}
)";
  const YAML::Node root = YAML::Load(yaml);
  const WorldSection s = parse_world_section(root["world"], "w.yaml");
  ASSERT_EQ(s.clearings.size(), 1u);
  const World cleared = build_world(s, 5, root["world"], "w.yaml");
  WorldSection plain = s;
  plain.clearings.clear();
  const World full = build_world(plain, 5, root["world"], "w.yaml");
  EXPECT_LT(cleared.catalogue().size(), full.catalogue().size());
  for (const auto& l : cleared.catalogue().landmarks()) {
    if (l.cls == ObjectClass::tree) {
      EXPECT_GT(std::abs(l.position.y()), 3.0) << l.id;
    }
  }
  // No trunk in the lane: a ray along it hits nothing but (possibly) the ground far away.
  Ray ray;
  ray.origin = Vec3(-15.0, 0.0, cleared.height_at(-15.0, 0.0) + 1.0);
  ray.direction = Vec3(1.0, 0.0, 0.0);
  ray.t_max = 30.0;
  const Hit hit = cleared.scene().cast(ray);
  EXPECT_TRUE(!hit.valid || hit.cls == ObjectClass::terrain);
}

TEST(WorldYaml, DemWindowOutsideTheRasterIsLocatedAtTheWindow) {
  const std::string yaml = "world:\n  generator: dem\n  dem:\n    path: /nonexistent.tif\n";
  const YAML::Node root = YAML::Load(yaml);
  const WorldSection s = parse_world_section(root["world"], "w.yaml");
  try {
    (void)build_world(s, 1, root["world"], "w.yaml");
    FAIL();
  } catch (const InputError& e) {
    ASSERT_TRUE(e.where().has_value());
    EXPECT_EQ(e.where()->line, 4) << e.what();
  }
}

}  // namespace
}  // namespace vtb::world
