#include "vtb/world/world.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <chrono>
#include <iostream>
#include <numbers>

#include <tbb/task_arena.h>

#include "vtb/core/error.hpp"

namespace vtb::world {
namespace {

WorldOptions small_mars() {
  WorldOptions config;
  config.generator = TerrainGenerator::mars;
  config.mars.size_x_m = 40.0;
  config.mars.size_y_m = 40.0;
  config.mars.resolution_m = 0.5;
  config.mars.craters.density_per_m2 = 0.01;
  return config;
}

TEST(World, FlatWorldQueries) {
  WorldOptions config;
  config.generator = TerrainGenerator::flat;
  config.flat.height_m = 2.5;
  const World world = World::build(config, RandomStream(1));
  EXPECT_DOUBLE_EQ(world.height_at(3.0, -4.0), 2.5);
  EXPECT_NEAR(world.normal_at(3.0, -4.0).z(), 1.0, 1e-12);
  EXPECT_TRUE(world.contains(24.9, -24.9));
  EXPECT_FALSE(world.contains(Vec2(25.1, 0.0)));
  EXPECT_TRUE(world.catalogue().empty());
  Ray ray;
  ray.origin = Vec3(0.0, 0.0, 4.0);
  ray.direction = Vec3(0.0, 0.0, -1.0);
  const Hit hit = world.scene().cast(ray);
  ASSERT_TRUE(hit.valid);
  EXPECT_NEAR(hit.range_m, 1.5, 1e-4);
  EXPECT_EQ(hit.cls, ObjectClass::terrain);
}

TEST(World, MarsSameSeedSameWorldDifferentSeedDifferent) {
  const WorldOptions config = small_mars();
  const World a = World::build(config, RandomStream(42));
  const World b = World::build(config, RandomStream(42));
  const World c = World::build(config, RandomStream(43));
  EXPECT_EQ(a.heightfield(), b.heightfield());
  EXPECT_EQ(a.catalogue(), b.catalogue());
  EXPECT_NE(a.heightfield().heights(), c.heightfield().heights());
  EXPECT_NE(a.catalogue(), c.catalogue());
  EXPECT_EQ(a.summary().rocks, a.catalogue().count(ObjectClass::rock));
  EXPECT_TRUE(a.summary().mars.has_value());
  EXPECT_GT(a.summary().triangles, 2u * 80u * 80u);
}

TEST(World, RaysFindCataloguedRocks) {
  const World world = World::build(small_mars(), RandomStream(42));
  int found = 0;
  int tried = 0;
  for (const Landmark& rock : world.catalogue().of_class(ObjectClass::rock)) {
    if (rock.diameter_m < 0.4) continue;
    ++tried;
    Ray ray;
    ray.origin = Vec3(rock.position.x(), rock.position.y(), rock.position.z() + 20.0);
    ray.direction = Vec3(0.0, 0.0, -1.0);
    const Hit hit = world.scene().cast(ray);
    ASSERT_TRUE(hit.valid);
    // Straight down on the centre of a rock: the rock (or a rock lying on top of it).
    found += hit.cls == ObjectClass::rock ? 1 : 0;
    if (hit.object_id == rock.id) {
      EXPECT_NEAR(hit.point.z(), rock.position.z() + rock.height_m, 0.35 * rock.height_m);
    }
  }
  ASSERT_GT(tried, 5);
  EXPECT_EQ(found, tried);
}

TEST(World, ForestWorldHitsTrees) {
  WorldOptions config;
  config.generator = TerrainGenerator::forest;
  config.forest.size_x_m = 30.0;
  config.forest.size_y_m = 30.0;
  config.forest.resolution_m = 0.5;
  const World world = World::build(config, RandomStream(3));
  ASSERT_GT(world.summary().trees, 50u);
  const Landmark tree = world.catalogue().of_class(ObjectClass::tree).front();
  Ray ray;
  ray.origin = Vec3(tree.position.x() - 1.0, tree.position.y(), tree.position.z() + 1.3);
  ray.direction = Vec3(1.0, 0.0, 0.0);
  const Hit hit = world.scene().cast(ray);
  ASSERT_TRUE(hit.valid);
  EXPECT_EQ(hit.object_id, tree.id);
  EXPECT_EQ(hit.cls, ObjectClass::tree);
  EXPECT_NEAR(hit.range_m, 1.0 - 0.5 * tree.diameter_m, 1e-3);
}

TEST(World, DemWorldKeepsGeoreference) {
  const char* dir = std::getenv("VTB_DATA_DIR");
  const std::filesystem::path path = dir != nullptr ? std::filesystem::path(dir) / "planetary" / "images_moon_dem.tif" : "";
  if (dir == nullptr || !std::filesystem::exists(path)) GTEST_SKIP() << "VTB_DATA_DIR unset or Moon DEM missing";
  WorldOptions config;
  config.generator = TerrainGenerator::dem;
  config.dem.path = path.string();
  config.dem.pixel_window = PixelWindow{500, 240, 32, 24};
  const World world = World::build(config, RandomStream(0));
  ASSERT_TRUE(world.georeference().has_value());
  EXPECT_TRUE(world.georeference()->geographic);
  EXPECT_TRUE(world.contains(0.0, 0.0));
  EXPECT_TRUE(world.summary().dem.has_value());
}

TEST(World, GeneratorNamesAndValidation) {
  EXPECT_EQ(parse_terrain_generator("forest"), TerrainGenerator::forest);
  try {
    (void)parse_terrain_generator("marz");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.suggestion().find("mars"), std::string::npos);
  }
  WorldOptions config = small_mars();
  config.mars.rocks.k = 5.0;
  EXPECT_THROW((void)World::build(config, RandomStream(1)), InputError);
  config = WorldOptions{};
  config.generator = TerrainGenerator::dem;  // no path
  EXPECT_THROW((void)World::build(config, RandomStream(1)), InputError);
}

// Not run by default: the default 256 m x 256 m, 0.25 m Mars scenario (timings for the report).
// Run with: world_test --gtest_also_run_disabled_tests --gtest_filter='*DefaultMars*'
TEST(World, DISABLED_DefaultMarsGenerationTime) {
  const WorldOptions config;  // defaults
  const World world = World::build(config, RandomStream(derive_seed(1, "world")));
  const WorldSummary& s = world.summary();
  std::cout << "nodes " << s.nx << "x" << s.ny << ", rocks " << s.rocks << ", craters " << s.craters << ", hills "
            << s.hills << ", triangles " << s.triangles << " (rock " << s.mars->rock_triangles << ")\n"
            << "relief " << s.mars->relief_s << " s, craters " << s.mars->craters_s << " s, rocks " << s.mars->rocks_s
            << " s, generate " << s.generate_s << " s, scene " << s.scene_s << " s (BVH " << world.scene().summary().commit_s << " s), total " << s.total_s << " s\n"
            << "rock area fraction " << s.mars->rock_area_fraction << "\n";

  // Rough ray throughput (a 3D-laser-like fan from 1.5 m above the ground; not a benchmark).
  std::vector<Ray> rays;
  const double z0 = world.height_at(0.0, 0.0) + 1.5;
  for (int e = 0; e < 64; ++e) {
    for (int a = 0; a < 4096; ++a) {
      const double azimuth = 2.0 * std::numbers::pi * a / 4096.0;
      const double elevation = -0.4 + 0.5 * e / 64.0;
      Ray r;
      r.origin = Vec3(0.0, 0.0, z0);
      r.direction = Vec3(std::cos(azimuth) * std::cos(elevation), std::sin(azimuth) * std::cos(elevation), std::sin(elevation));
      r.t_max = 100.0;
      rays.push_back(r);
    }
  }
  std::vector<Hit> hits(rays.size());
  auto rate = [&](auto&& fn) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    return static_cast<double>(rays.size()) / std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  for (int repeat = 0; repeat < 3; ++repeat) {
  const double bare = rate([&] {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (const Ray& ray : rays) {
      RTCRayHit rh{};
      rh.ray.org_x = static_cast<float>(ray.origin.x());
      rh.ray.org_y = static_cast<float>(ray.origin.y());
      rh.ray.org_z = static_cast<float>(ray.origin.z());
      rh.ray.dir_x = static_cast<float>(ray.direction.x());
      rh.ray.dir_y = static_cast<float>(ray.direction.y());
      rh.ray.dir_z = static_cast<float>(ray.direction.z());
      rh.ray.tfar = static_cast<float>(ray.t_max);
      rh.ray.mask = 0xFFFFFFFFU;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(world.scene().raw(), &context, &rh);
    }
  });
  double one = 0.0;
  {
    tbb::task_arena arena(1);
    one = rate([&] { arena.execute([&] { world.scene().cast(rays, hits); }); });
  }
  double two = 0.0;
  {
    tbb::task_arena arena(2);
    two = rate([&] { arena.execute([&] { world.scene().cast(rays, hits); }); });
  }
  std::cout << "rays/s: bare rtcIntersect1 loop " << bare << ", Scene::cast 1 thread " << one << ", 2 threads " << two
            << "\n";
  }
}

}  // namespace
}  // namespace vtb::world
