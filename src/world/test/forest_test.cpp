#include "vtb/world/forest.hpp"

#include <gtest/gtest.h>

#include "vtb/core/error.hpp"

namespace vtb::world {
namespace {

ForestOptions small_forest() {
  ForestOptions c;
  c.size_x_m = 60.0;
  c.size_y_m = 60.0;
  c.resolution_m = 0.5;
  return c;
}

std::vector<Vec2> trunk_positions(const ForestTerrain& t) {
  std::vector<Vec2> p;
  for (const auto& c : t.content.objects.cylinders) {
    if (c.cls == ObjectClass::tree) p.push_back(c.axis_xy);
  }
  return p;
}

TEST(Forest, MeanNearestNeighbourSpacingMatchesConfig) {
  for (double spacing : {2.5, 4.0}) {
    ForestOptions config = small_forest();
    config.mean_spacing_m = spacing;
    const ForestTerrain t = generate_forest(config, RandomStream(31));
    const std::vector<Vec2> trees = trunk_positions(t);
    ASSERT_GT(trees.size(), 80u);
    const double mean_nn = mean_nearest_neighbour_distance(trees);
    EXPECT_NEAR(mean_nn / spacing, 1.0, 0.10) << "spacing " << spacing;
    EXPECT_NEAR(t.summary.mean_nn_spacing_m, mean_nn, 1e-12);
  }
}

TEST(Forest, TrunkDiametersHeightsAndTaper) {
  ForestOptions config = small_forest();
  const ForestTerrain t = generate_forest(config, RandomStream(8));
  double sum = 0.0;
  const auto trees = t.content.catalogue.of_class(ObjectClass::tree);
  ASSERT_EQ(trees.size(), t.summary.trees);
  for (const Landmark& l : trees) {
    EXPECT_GE(l.diameter_m, 0.2);
    EXPECT_LE(l.diameter_m, 0.6);
    EXPECT_GE(l.height_m, 6.0);
    EXPECT_LE(l.height_m, 12.0);
    sum += l.diameter_m;
  }
  EXPECT_NEAR(sum / static_cast<double>(trees.size()), 0.4, 0.02);
  for (const CylinderObject& c : t.content.objects.cylinders) {
    if (c.cls != ObjectClass::tree) continue;
    const Landmark* l = t.content.catalogue.find(c.id);
    ASSERT_NE(l, nullptr);
    EXPECT_NEAR(2.0 * c.radius_at(l->position.z() + 1.3), l->diameter_m, 1e-9);  // breast-height diameter
    EXPECT_LT(c.radius_top, c.radius_base);                                       // tapered
    EXPECT_LT(c.z_base, t.content.heightfield.height_at(c.axis_xy.x(), c.axis_xy.y()));
  }
}

TEST(Forest, LognormalDiametersStayInRange) {
  ForestOptions config = small_forest();
  config.dbh_distribution = DiameterDistribution::lognormal;
  const ForestTerrain t = generate_forest(config, RandomStream(8));
  for (const Landmark& l : t.content.catalogue.of_class(ObjectClass::tree)) {
    EXPECT_GE(l.diameter_m, 0.2);
    EXPECT_LE(l.diameter_m, 0.6);
  }
}

TEST(Forest, ClutterIsCataloguedAndClearOfTrunks) {
  const ForestTerrain t = generate_forest(small_forest(), RandomStream(4));
  EXPECT_GT(t.summary.clutter, 50u);
  EXPECT_EQ(t.content.catalogue.count(ObjectClass::clutter), t.summary.clutter);
  const auto trees = t.content.catalogue.of_class(ObjectClass::tree);
  for (const Landmark& c : t.content.catalogue.of_class(ObjectClass::clutter)) {
    for (const Landmark& tree : trees) {
      EXPECT_GT((c.position.head<2>() - tree.position.head<2>()).norm(), 0.5 * (c.diameter_m + tree.diameter_m));
    }
  }
}

TEST(Forest, DeterministicFromSeed) {
  const ForestTerrain a = generate_forest(small_forest(), RandomStream(1));
  const ForestTerrain b = generate_forest(small_forest(), RandomStream(1));
  const ForestTerrain c = generate_forest(small_forest(), RandomStream(2));
  EXPECT_EQ(a.content.heightfield, b.content.heightfield);
  EXPECT_EQ(a.content.catalogue, b.content.catalogue);
  EXPECT_EQ(a.content.objects, b.content.objects);
  EXPECT_NE(a.content.catalogue, c.content.catalogue);
}

TEST(Forest, ValidateRejectsBadValues) {
  ForestOptions config;
  config.mean_spacing_m = 0.0;
  EXPECT_THROW(config.validate(), InputError);
  config = ForestOptions{};
  config.dbh_min_m = 0.7;
  EXPECT_THROW(config.validate(), InputError);
  config = ForestOptions{};
  config.jitter = 0.6;
  EXPECT_THROW(config.validate(), InputError);
}

}  // namespace
}  // namespace vtb::world
