#include "vtb/world/mars.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vtb/core/error.hpp"

namespace vtb::world {
namespace {

MarsTerrainOptions small_options() {
  MarsTerrainOptions c;
  c.size_x_m = 48.0;
  c.size_y_m = 40.0;
  c.resolution_m = 0.5;
  c.craters.density_per_m2 = 0.01;
  c.rocks.k = 0.05;
  c.rocks.min_diameter_m = 0.15;
  return c;
}

TEST(GolombekRapp, ModelFunctions) {
  EXPECT_NEAR(golombek_rapp::q(0.05), 1.79 + 0.152 / 0.05, 1e-12);
  EXPECT_NEAR(golombek_rapp::cumulative_area_fraction(0.1, 0.0), 0.1, 1e-12);
  // n(D) * pi D^2 / 4 integrated over [D, inf) gives back F_k(D).
  const double k = 0.08;
  double area = 0.0;
  const double step = 1e-4;
  for (double d = 0.3 + 0.5 * step; d < 10.0; d += step) {
    area += golombek_rapp::number_density(k, d) * std::numbers::pi * d * d / 4.0 * step;
  }
  EXPECT_NEAR(area, golombek_rapp::cumulative_area_fraction(k, 0.3), 1e-6);
  // Simpson in ln D against a fine midpoint sum.
  double count = 0.0;
  for (double d = 0.1 + 0.5 * step; d < 3.0; d += step) count += golombek_rapp::number_density(k, d) * step;
  EXPECT_NEAR(golombek_rapp::cumulative_number(k, 0.1, 3.0), count, 1e-3 * count);
}

TEST(GolombekRapp, SampledRocksFollowCumulativeFractionalArea) {
  // 20000 m^2 at k = 0.1 (fixed seed): ~36000 rocks >= 0.1 m.
  RockOptions config;
  config.k = 0.1;
  config.min_diameter_m = 0.1;
  config.max_diameter_m = 3.0;
  const double area = 20000.0;
  RandomStream rng(2024);
  const std::vector<double> diameters = sample_rock_diameters(config, area, rng);
  const double expected_count = golombek_rapp::cumulative_number(config.k, 0.1, 3.0) * area;
  EXPECT_NEAR(static_cast<double>(diameters.size()), expected_count, 5.0 * std::sqrt(expected_count));
  for (double threshold : {0.3, 0.5}) {
    double covered = 0.0;
    for (double d : diameters) {
      ASSERT_GE(d, 0.1);
      ASSERT_LE(d, 3.0);
      if (d >= threshold) covered += std::numbers::pi * d * d / 4.0;
    }
    const double expected = golombek_rapp::cumulative_area_fraction(config.k, threshold) -
                            golombek_rapp::cumulative_area_fraction(config.k, config.max_diameter_m);
    const double tolerance = threshold == 0.3 ? 0.15 : 0.20;
    EXPECT_NEAR(covered / area / expected, 1.0, tolerance) << "D >= " << threshold;
  }
}

TEST(Craters, PowerLawSizeFrequency) {
  CraterOptions config;
  config.density_per_m2 = 0.05;
  config.min_diameter_m = 1.0;
  config.max_diameter_m = 100.0;
  RandomStream rng(7);
  const std::vector<double> d = sample_crater_diameters(config, 1e5, rng);  // ~5000 craters
  ASSERT_GT(d.size(), 4000u);
  auto above = [&](double x) { return static_cast<double>(std::count_if(d.begin(), d.end(), [x](double v) { return v >= x; })); };
  // N(>2)/N(>1) = 2^-2, N(>4)/N(>1) = 4^-2 for b = 2.
  EXPECT_NEAR(above(2.0) / above(1.0), 0.25, 0.03);
  EXPECT_NEAR(above(4.0) / above(1.0), 0.0625, 0.012);
}

TEST(Craters, ProfileBowlRimEjecta) {
  const CraterOptions c;
  const double d = 10.0;
  EXPECT_NEAR(crater_profile(c, d, 1.0, 0.0), -0.2 * d, 1e-12);  // depth/diameter 0.2
  EXPECT_NEAR(crater_profile(c, d, 1.0, 5.0), 0.04 * d, 1e-12);  // rim 0.04 D at r = R
  // Ejecta ~ (r/R)^-3 (minus the small taper to zero at the blanket's edge).
  const double tail = std::pow(c.ejecta_extent, -3.0);
  EXPECT_NEAR(crater_profile(c, d, 1.0, 10.0), 0.04 * d * (0.125 - tail) / (1.0 - tail), 1e-12);
  EXPECT_DOUBLE_EQ(crater_profile(c, d, 1.0, 5.0 * c.ejecta_extent + 0.1), 0.0);
  EXPECT_NEAR(crater_profile(c, d, 0.5, 0.0), -0.1 * d, 1e-12);  // degraded: shallower
}

TEST(MarsTerrain, SameSeedSameTerrainDifferentSeedDifferent) {
  const MarsTerrainOptions config = small_options();
  const MarsTerrain a = generate_mars(config, RandomStream(11));
  const MarsTerrain b = generate_mars(config, RandomStream(11));
  const MarsTerrain c = generate_mars(config, RandomStream(12));
  EXPECT_EQ(a.content.heightfield, b.content.heightfield);
  EXPECT_EQ(a.content.catalogue, b.content.catalogue);
  EXPECT_EQ(a.content.objects, b.content.objects);
  EXPECT_NE(a.content.heightfield.heights(), c.content.heightfield.heights());
  EXPECT_NE(a.content.catalogue, c.content.catalogue);
  EXPECT_GT(a.summary.craters, 0u);
  EXPECT_GT(a.summary.rocks, 100u);
  EXPECT_EQ(a.summary.hills, 3u);
  EXPECT_EQ(a.content.catalogue.size(), a.summary.rocks + a.summary.craters + a.summary.hills);
  EXPECT_EQ(a.content.objects.meshes.size(), a.summary.rocks);
}

TEST(MarsTerrain, StreamsAreIndependentPerStage) {
  // More craters change the ground heights, but not where the rocks are or how large they are.
  MarsTerrainOptions config = small_options();
  const MarsTerrain a = generate_mars(config, RandomStream(5));
  config.craters.density_per_m2 = 0.02;
  const MarsTerrain b = generate_mars(config, RandomStream(5));
  const auto ra = a.content.catalogue.of_class(ObjectClass::rock);
  const auto rb = b.content.catalogue.of_class(ObjectClass::rock);
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t i = 0; i < ra.size(); ++i) {
    EXPECT_EQ(ra[i].position.x(), rb[i].position.x());
    EXPECT_EQ(ra[i].diameter_m, rb[i].diameter_m);
  }
}

TEST(MarsTerrain, CataloguedRocksFollowGolombekRappOverALargeArea) {
  // A generated world (not just the sampler): 120 m x 120 m, k = 0.1, fixed seed.
  MarsTerrainOptions config;
  config.size_x_m = 120.0;
  config.size_y_m = 120.0;
  config.resolution_m = 1.0;
  config.rocks.k = 0.1;
  config.rocks.min_diameter_m = 0.2;
  config.craters.density_per_m2 = 0.0;
  config.hills.count = 0;
  const MarsTerrain t = generate_mars(config, RandomStream(99));
  const double area = 120.0 * 120.0;
  double covered = 0.0;
  for (const Landmark& l : t.content.catalogue.of_class(ObjectClass::rock)) {
    EXPECT_NEAR(l.height_m, 0.5 * l.diameter_m, 1e-12);
    EXPECT_NEAR(l.position.z(), t.content.heightfield.height_at(l.position.x(), l.position.y()), 1e-9);
    if (l.diameter_m >= 0.3) covered += std::numbers::pi * l.diameter_m * l.diameter_m / 4.0;
  }
  const double expected = golombek_rapp::cumulative_area_fraction(0.1, 0.3) - golombek_rapp::cumulative_area_fraction(0.1, 3.0);
  EXPECT_NEAR(covered / area / expected, 1.0, 0.15);
}

TEST(MarsTerrain, CratersAreDepressionsWithRaisedRims) {
  MarsTerrainOptions config = small_options();
  config.relief.amplitude_m = 0.0;
  config.hills.count = 0;
  config.rocks.k = 0.0;
  config.craters.density_per_m2 = 0.0005;
  config.craters.min_diameter_m = 8.0;
  config.craters.max_diameter_m = 10.0;
  config.craters.min_freshness = 1.0;
  config.size_x_m = 200.0;
  config.size_y_m = 200.0;
  const MarsTerrain t = generate_mars(config, RandomStream(3));
  ASSERT_GT(t.summary.craters, 0u);
  for (const Landmark& l : t.content.catalogue.of_class(ObjectClass::crater)) {
    const double floor = t.content.heightfield.height_at(l.position.x(), l.position.y());
    const double rim = t.content.heightfield.height_at(l.position.x() + 0.5 * l.diameter_m, l.position.y());
    EXPECT_LT(floor, rim - 0.15 * l.diameter_m);
  }
}

TEST(MarsTerrain, ValidateNamesTheField) {
  MarsTerrainOptions config;
  config.rocks.k = -0.1;
  try {
    config.validate();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mars.rocks.k"), std::string::npos) << e.what();
  }
  config = MarsTerrainOptions{};
  config.craters.max_diameter_m = 0.5;
  EXPECT_THROW(config.validate(), InputError);
  config = MarsTerrainOptions{};
  config.resolution_m = 0.0;
  EXPECT_THROW(config.validate(), InputError);
  config = MarsTerrainOptions{};
  config.regolith.reflectivity = 2.0;
  EXPECT_THROW(config.validate(), InputError);
}

}  // namespace
}  // namespace vtb::world
