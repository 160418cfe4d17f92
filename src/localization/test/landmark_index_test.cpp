#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vtb/core/random.hpp"
#include "vtb/localization/landmark_index.hpp"

using vtb::localization::LandmarkIndex;
using vtb::localization::LandmarkMap;

namespace {

LandmarkMap random_map(std::size_t n, double extent, std::uint64_t seed) {
  vtb::RandomStream rng(seed);
  LandmarkMap m;
  const char* classes[] = {"tree", "rock", "crater"};
  for (std::uint32_t i = 0; i < n; ++i) {
    // Clustered and spread points, so cells hold very different counts.
    const double cx = rng.bernoulli(0.3) ? rng.uniform(-5, 5) : rng.uniform(-extent, extent);
    const double cy = rng.bernoulli(0.3) ? rng.uniform(-5, 5) : rng.uniform(-extent, extent);
    m.add(i, classes[rng.uniform_index(3)], cx, cy, 0, 0.5, 1, 0.3);
  }
  return m;
}

}  // namespace

class LandmarkIndexVsBruteForce : public ::testing::TestWithParam<double> {};

TEST_P(LandmarkIndexVsBruteForce, RadiusAndNearestMatch) {
  const LandmarkMap map = random_map(2000, 200.0, 3);
  const LandmarkIndex index(map, GetParam());
  vtb::RandomStream rng(11);
  for (int q = 0; q < 500; ++q) {
    const auto cls = static_cast<vtb::localization::ClassId>(rng.uniform_index(3));
    const double x = rng.uniform(-260, 260);  // some queries outside the map's extent
    const double y = rng.uniform(-260, 260);
    const double r = rng.uniform(0, 30);
    std::vector<std::size_t> expected;
    std::optional<std::size_t> best;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < map.size(); ++i) {
      if (map[i].class_id != cls) continue;
      const double d = std::hypot(map[i].x - x, map[i].y - y);
      if (d <= r) expected.push_back(i);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    EXPECT_EQ(index.within_radius(cls, x, y, r), expected) << "query " << q;
    const auto nn = index.nearest(cls, x, y);
    ASSERT_TRUE(nn.has_value());
    EXPECT_EQ(nn->index, *best) << "query " << q;
    EXPECT_DOUBLE_EQ(nn->distance_m, best_d);
    const auto bounded = index.nearest(cls, x, y, r);
    EXPECT_EQ(bounded.has_value(), best_d <= r);
  }
}

INSTANTIATE_TEST_SUITE_P(CellSizes, LandmarkIndexVsBruteForce, ::testing::Values(0.0, 0.7, 5.0, 80.0));

TEST(LandmarkIndex, UnknownClassAndNonFiniteQueriesAreEmpty) {
  const LandmarkMap map = random_map(100, 50.0, 5);
  const LandmarkIndex index(map);
  EXPECT_TRUE(index.within_radius(99, 0, 0, 100).empty());
  EXPECT_FALSE(index.nearest(99, 0, 0).has_value());
  EXPECT_FALSE(index.nearest(0, std::nan(""), 0).has_value());
  EXPECT_TRUE(index.within_radius(0, std::nan(""), 0, 10).empty());
  EXPECT_DOUBLE_EQ(index.max_sigma_xy(0), 0.3);
}

TEST(LandmarkIndex, SingleLandmark) {
  LandmarkMap map;
  map.add(1, "tree", 3, 4, 0, 0, 0, 0.1);
  const LandmarkIndex index(map);
  ASSERT_TRUE(index.nearest(0, 0, 0).has_value());
  EXPECT_DOUBLE_EQ(index.nearest(0, 0, 0)->distance_m, 5.0);
  EXPECT_EQ(index.within_radius(0, 0, 0, 5.0).size(), 1U);
  EXPECT_TRUE(index.within_radius(0, 0, 0, 4.99).empty());
}
