#include "vtb/localization/map_from_world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/world/forest.hpp"

using vtb::InputError;
using vtb::RandomStream;
using vtb::localization::map_from_catalogue;
using vtb::localization::MapFromWorldOptions;
using vtb::localization::MapFromWorldResult;
using vtb::world::Extents2;
using vtb::world::LandmarkCatalogue;
using vtb::world::ObjectClass;

namespace {

// A 300 m x 300 m stand: about 7 400 trees at 2.5 m spacing (no clutter), generated once.
const vtb::world::ForestTerrain& big_forest() {
  static const vtb::world::ForestTerrain forest = [] {
    vtb::world::ForestOptions c;
    c.size_x_m = 300.0;
    c.size_y_m = 300.0;
    c.resolution_m = 1.0;
    c.clutter_density_per_m2 = 0.0;
    return vtb::world::generate_forest(c, RandomStream(11));
  }();
  return forest;
}

MapFromWorldResult forest_map(const MapFromWorldOptions& config) {
  const auto& f = big_forest();
  return map_from_catalogue(f.content.catalogue, f.content.heightfield.extents(), config,
                            [&f](double x, double y) { return f.content.heightfield.height_at(x, y); });
}

// |observed - expected| of a binomial count, in standard deviations.
double binomial_z(std::size_t k, std::size_t n, double p) {
  return std::abs(static_cast<double>(k) - static_cast<double>(n) * p) / std::sqrt(static_cast<double>(n) * p * (1.0 - p));
}

// Rocks of diameters 0.1, 0.2, ... 3.0 m and as many trees, on a 100 m square.
LandmarkCatalogue rocks_and_trees() {
  LandmarkCatalogue c;
  RandomStream rng(5);
  std::uint32_t id = 1;
  for (int i = 1; i <= 30; ++i) {
    for (int rep = 0; rep < 20; ++rep) {
      c.add({.id = id++, .cls = ObjectClass::rock, .position = {rng.uniform(-50, 50), rng.uniform(-50, 50), 0.0},
             .diameter_m = 0.1 * i, .height_m = 0.05 * i});
      c.add({.id = id++, .cls = ObjectClass::tree, .position = {rng.uniform(-50, 50), rng.uniform(-50, 50), 0.0},
             .diameter_m = 0.3, .height_m = 10.0});
    }
  }
  return c;
}

const Extents2 kSquare{-50.0, -50.0, 50.0, 50.0};

}  // namespace

TEST(MapFromWorld, OmissionCommissionAndNoiseHaveTheConfiguredStatistics) {
  MapFromWorldOptions config;
  config.omission_rate = 0.2;
  config.commission_rate = 0.1;
  config.sigma_m = 0.5;
  config.seed = 3;
  const MapFromWorldResult r = forest_map(config);
  const auto& catalogue = big_forest().content.catalogue;
  const auto& tree = r.summary.classes.at(0);
  ASSERT_EQ(tree.class_name, "tree");
  ASSERT_GT(tree.in_world, 7000U);
  EXPECT_EQ(tree.in_world, catalogue.count(ObjectClass::tree));
  EXPECT_EQ(tree.too_small, 0U);
  EXPECT_EQ(tree.omitted + tree.mapped, tree.in_world);
  // Within 4 standard deviations of the binomial count (a failure by chance: < 1e-4).
  EXPECT_LT(binomial_z(tree.omitted, tree.in_world, 0.2), 4.0) << tree.omitted << " of " << tree.in_world;
  EXPECT_EQ(tree.in_map, tree.mapped + tree.false_added);
  EXPECT_LT(binomial_z(tree.false_added, tree.in_map, 0.1), 4.0) << tree.false_added << " of " << tree.in_map;
  EXPECT_EQ(r.map.size(), tree.in_map);
  EXPECT_EQ(r.summary.false_landmarks, tree.false_added);

  // Position noise: per-axis sample sigma of the mapped true trees within 3 % of 0.5 m (the
  // standard error of a sigma estimate from ~12 000 values is 0.7 %).
  double sum_sq = 0.0;
  std::size_t n = 0;
  std::size_t false_seen = 0;
  const Extents2 area = big_forest().content.heightfield.extents();
  for (const auto& lm : r.map.landmarks()) {
    EXPECT_EQ(lm.sigma_xy, 0.5);
    EXPECT_EQ(r.map.class_name(lm.class_id), "tree");
    const auto* truth = catalogue.find(lm.id);
    if (truth == nullptr) {
      ++false_seen;
      EXPECT_TRUE(area.contains(lm.x, lm.y));
      EXPECT_GE(lm.diameter, 0.2);  // sizes of real trees (dbh in [0.2, 0.6], no size error)
      EXPECT_LE(lm.diameter, 0.6);
      EXPECT_GT(lm.height, 0.0);
      continue;
    }
    sum_sq += (lm.x - truth->position.x()) * (lm.x - truth->position.x());
    sum_sq += (lm.y - truth->position.y()) * (lm.y - truth->position.y());
    n += 2;
    EXPECT_EQ(lm.z, truth->position.z());
    EXPECT_EQ(lm.diameter, truth->diameter_m);
  }
  EXPECT_EQ(false_seen, tree.false_added);
  const double sigma = std::sqrt(sum_sq / static_cast<double>(n));
  EXPECT_NEAR(sigma, 0.5, 0.015);
  EXPECT_NEAR(tree.position_rms_m, 0.5 * std::sqrt(2.0), 0.03);
}

TEST(MapFromWorld, SameSeedSameMapOtherSeedOtherMap) {
  MapFromWorldOptions config;
  config.omission_rate = 0.1;
  config.commission_rate = 0.05;
  config.size_error = 0.1;
  config.seed = 9;
  const auto a = forest_map(config);
  const auto b = forest_map(config);
  EXPECT_TRUE(a.map == b.map);
  EXPECT_EQ(a.map.to_csv(), b.map.to_csv());
  config.seed = 10;
  const auto c = forest_map(config);
  EXPECT_FALSE(a.map == c.map);
}

TEST(MapFromWorld, ChangingOneRateDoesNotReshuffleTheOtherErrors) {
  MapFromWorldOptions config;
  config.seed = 4;
  const auto all = map_from_catalogue(rocks_and_trees(), kSquare, config);
  config.omission_rate = 0.5;
  const auto fewer = map_from_catalogue(rocks_and_trees(), kSquare, config);
  ASSERT_LT(fewer.map.size(), all.map.size());
  for (const auto& lm : fewer.map.landmarks()) {
    const auto i = all.map.find(lm.id);
    ASSERT_TRUE(i.has_value());
    EXPECT_EQ(all.map[*i].x, lm.x);
    EXPECT_EQ(all.map[*i].y, lm.y);
  }
}

TEST(MapFromWorld, LandmarksBelowTheMinimumSizeAreNotMapped) {
  const LandmarkCatalogue catalogue = rocks_and_trees();
  MapFromWorldOptions config;  // default: rocks under 1 m are not in the map
  config.size_error = 0.2;
  const auto r = map_from_catalogue(catalogue, kSquare, config);
  std::size_t small_rocks = 0;
  for (const auto& lm : catalogue.landmarks()) small_rocks += lm.cls == ObjectClass::rock && lm.diameter_m < 1.0 ? 1 : 0;
  ASSERT_GT(small_rocks, 100U);
  const auto& rock = r.summary.classes.at(1);
  ASSERT_EQ(rock.class_name, "rock");
  EXPECT_EQ(rock.too_small, small_rocks);
  EXPECT_EQ(rock.mapped, rock.in_world - small_rocks);
  for (const auto& lm : r.map.landmarks()) {
    EXPECT_GE(catalogue.find(lm.id)->diameter_m, r.map.class_name(lm.class_id) == "rock" ? 1.0 : 0.0);
  }
  // Trees (0.3 m) are kept: their class has no minimum; a global minimum above 0.3 m drops them.
  EXPECT_EQ(r.summary.classes.at(0).mapped, 600U);
  config.min_size_m = 0.5;
  EXPECT_EQ(map_from_catalogue(catalogue, kSquare, config).summary.classes.at(0).mapped, 0U);
}

TEST(MapFromWorld, ClassConfusionSwapsToAnotherPresentClass) {
  MapFromWorldOptions config;
  config.min_size_m_per_class.clear();
  config.confusion_rate = 0.3;
  config.sigma_m_per_class = {{"rock", 1.5}};
  const LandmarkCatalogue catalogue = rocks_and_trees();
  const auto r = map_from_catalogue(catalogue, kSquare, config);
  std::size_t swapped = 0;
  for (const auto& lm : r.map.landmarks()) {
    const auto* truth = catalogue.find(lm.id);
    const std::string true_class(vtb::world::to_string(truth->cls));
    // The uncertainty is the sigma of the true class (the position error comes from it).
    EXPECT_EQ(lm.sigma_xy, true_class == "rock" ? 1.5 : 0.5);
    if (r.map.class_name(lm.class_id) != true_class) ++swapped;
  }
  const std::size_t relabelled = r.summary.classes[0].relabelled + r.summary.classes[1].relabelled;
  EXPECT_EQ(swapped, relabelled);
  EXPECT_LT(binomial_z(swapped, r.map.size(), 0.3), 4.0) << swapped << " of " << r.map.size();
  // Craters and hills are absent from the world: nothing is swapped into them.
  EXPECT_EQ(r.summary.classes[2].in_map + r.summary.classes[3].in_map, 0U);
}

TEST(MapFromWorld, ConfigValidationNamesTheField) {
  MapFromWorldOptions config;
  config.omission_rate = 1.5;
  try {
    config.validate();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("omission_rate"), std::string::npos) << e.what();
  }
  config = {};
  config.classes = {"tres"};
  try {
    config.validate();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tree"), std::string::npos) << e.what();  // the suggestion
  }
  config = {};
  config.commission_rate = 0.95;
  EXPECT_THROW(config.validate(), InputError);
}

TEST(MapFromWorld, ReadsTheFromWorldBlock) {
  const YAML::Node block = YAML::Load(
      "sigma_m: 0.8\n"
      "omission_rate: 0.1\n"
      "classes: [tree, rock]\n"
      "sigma_m_per_class: {rock: 1.2}\n"
      "min_size_m_per_class: {rock: 0.5}\n"
      "seed: 12\n");
  MapFromWorldOptions config;
  vtb::localization::read_map_from_world_options(block, "s.yaml", "map.from_world", config);
  EXPECT_EQ(config.sigma_m, 0.8);
  EXPECT_EQ(config.omission_rate, 0.1);
  EXPECT_EQ(config.classes, (std::vector<std::string>{"tree", "rock"}));
  EXPECT_EQ(config.sigma_for("rock"), 1.2);
  EXPECT_EQ(config.sigma_for("tree"), 0.8);
  EXPECT_EQ(config.min_size_for("rock"), 0.5);
  EXPECT_EQ(config.seed, 12U);

  const auto error_of = [](const std::string& text) -> std::string {
    MapFromWorldOptions c;
    try {
      vtb::localization::read_map_from_world_options(YAML::Load(text), "s.yaml", "map.from_world", c);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of("sigma_m: 0.5\nomision_rate: 0.1\n").find("s.yaml:2"), std::string::npos)
      << error_of("sigma_m: 0.5\nomision_rate: 0.1\n");
  EXPECT_NE(error_of("sigma_m: 0.5\nomision_rate: 0.1\n").find("omission_rate"), std::string::npos);  // suggestion
  EXPECT_NE(error_of("sigma_m: lots\n").find("s.yaml:1"), std::string::npos);
  EXPECT_NE(error_of("sigma_m_per_class: {rok: 1}\n").find("rock"), std::string::npos);
  const std::string range = error_of("x: 1\n");
  EXPECT_NE(range.find("unknown key 'x'"), std::string::npos) << range;
  const std::string bad_rate = error_of("\n\ncommission_rate: 2\n");
  EXPECT_NE(bad_rate.find("s.yaml:3"), std::string::npos) << bad_rate;
  EXPECT_NE(bad_rate.find("commission_rate"), std::string::npos) << bad_rate;
}
