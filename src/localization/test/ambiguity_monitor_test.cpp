#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "input_error_message.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/ambiguity_monitor.hpp"

using namespace vtb;
using namespace vtb::localization;
using vtb::localization::test::input_error_message;

namespace {

// Six same-class landmarks, point-symmetric about (5, 3), plus one off-symmetry landmark.
const std::vector<std::pair<double, double>> kSymmetric = {{1, 1}, {9, 5}, {2, 5}, {8, 1}, {4, 0}, {6, 6}, {5, 2.5}};

LandmarkMap one_class_map(const std::vector<std::pair<double, double>>& pts) {
  LandmarkMap map;
  map.intern_class("tube");
  std::uint32_t id = 1;
  for (auto [x, y] : pts) map.add(Landmark{id++, 0, x, y, 0.0, 0.0, 0.0, 0.02});
  return map;
}

bool is_identity(const Pose2& t, double tol) {
  return std::hypot(t.x, t.y) < tol && std::abs(wrap_angle(t.theta)) < 0.1;
}

AmbiguityOptions checking() {
  AmbiguityOptions o;
  o.check = true;
  return o;
}

// What the robot sees of the map from `pose`: every landmark within +-1 rad of its heading.
PreparedObservations seen_from(const LandmarkLikelihood& lik, const Pose2& pose) {
  std::vector<LocalLandmark> local;
  const Pose2 inv = pose.inverse();
  RandomStream rng(8);
  for (auto [x, y] : kSymmetric) {
    const Vec2 p = inv * Vec2(x, y);
    const double b = std::atan2(p.y(), p.x());
    if (std::abs(b) > 1.0) continue;
    local.push_back(LocalLandmark::from_range_bearing(0, p.norm() + 0.02 * rng.normal(), b, 0.05, 0.01));
  }
  return lik.prepare(local);
}

}  // namespace

// --- find_self_similarities ---------------------------------------------------------------------------

TEST(FindSelfSimilarities, APointSymmetricMapGivesTheHalfTurnAboutItsCentre) {
  const auto found = find_self_similarities(one_class_map(kSymmetric), AmbiguityOptions{});
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(std::abs(found[0].theta), std::numbers::pi, 0.05);
  const Vec2 c = found[0] * Vec2(5.0, 3.0);  // the centre maps onto itself
  EXPECT_NEAR(c.x(), 5.0, 0.2);
  EXPECT_NEAR(c.y(), 3.0, 0.2);
}

TEST(FindSelfSimilarities, AnAsymmetricMapGivesNone) {
  RandomStream rng(12);
  std::vector<std::pair<double, double>> pts;
  for (int i = 0; i < 12; ++i) pts.emplace_back(rng.uniform(0, 30), rng.uniform(0, 30));
  EXPECT_TRUE(find_self_similarities(one_class_map(pts), AmbiguityOptions{}).empty());
  // The symmetric layout with every landmark its own class: none either.
  LandmarkMap distinct;
  std::uint32_t id = 1;
  for (auto [x, y] : kSymmetric) {
    std::string name = "l";
    name += std::to_string(id);  // not `"l" + std::to_string(id)`: GCC 12 -O3 -Wrestrict false positive (GCC bug 105329)
    distinct.add(Landmark{id, distinct.intern_class(name), x, y, 0.0, 0.0, 0.0, 0.02});
    ++id;
  }
  EXPECT_TRUE(find_self_similarities(distinct, AmbiguityOptions{}).empty());
}

TEST(FindSelfSimilarities, ASquareGivesItsThreeTurnsNeverTheIdentityAndAtMostMaxHypotheses) {
  const LandmarkMap square = one_class_map({{0, 0}, {10, 0}, {10, 10}, {0, 10}});
  const auto all = find_self_similarities(square, AmbiguityOptions{});
  ASSERT_EQ(all.size(), 3u);
  std::vector<double> turns;
  for (const auto& t : all) {
    EXPECT_FALSE(is_identity(t, 0.7));
    const Vec2 c = t * Vec2(5.0, 5.0);  // about the square's centre
    EXPECT_NEAR(c.x(), 5.0, 1e-9);
    EXPECT_NEAR(c.y(), 5.0, 1e-9);
    turns.push_back(std::abs(wrap_angle(t.theta)));
  }
  std::sort(turns.begin(), turns.end());
  EXPECT_NEAR(turns[0], std::numbers::pi / 2, 1e-9);
  EXPECT_NEAR(turns[1], std::numbers::pi / 2, 1e-9);
  EXPECT_NEAR(turns[2], std::numbers::pi, 1e-9);
  AmbiguityOptions two;
  two.max_hypotheses = 2;
  const auto strongest = find_self_similarities(square, two);
  ASSERT_EQ(strongest.size(), 2u);
  EXPECT_EQ(strongest[0], all[0]);  // the strongest of the full list, in order
  EXPECT_EQ(strongest[1], all[1]);
  for (const auto& t : find_self_similarities(one_class_map(kSymmetric), AmbiguityOptions{}))
    EXPECT_FALSE(is_identity(t, 0.7));
}

TEST(FindSelfSimilarities, TooSmallOrTooLargeMapsAreNotAnalysed) {
  EXPECT_TRUE(find_self_similarities(one_class_map({{0, 0}, {10, 0}}), AmbiguityOptions{}).empty());
  AmbiguityOptions small;
  small.max_map_size = 6;  // the symmetric map has 7
  EXPECT_TRUE(find_self_similarities(one_class_map(kSymmetric), small).empty());
}

// --- AmbiguityMonitor -----------------------------------------------------------------------------------

TEST(AmbiguityMonitor, FindsNothingUnlessChecking) {
  const LandmarkMap map = one_class_map(kSymmetric);
  EXPECT_FALSE(AmbiguityMonitor(map, AmbiguityOptions{}, 1).active());
  const AmbiguityMonitor on(map, checking(), 1);
  EXPECT_TRUE(on.active());
  EXPECT_EQ(on.self_similarities().size(), 1u);
}

// The main belief sits (confidently) on the mirrored pose; the alternative, the truth, explains the
// off-symmetry landmark. With forgetting 1 and the same local map every time, the evidence grows by
// the same amount d per map and the monitor switches at the first map where k * d > margin.
TEST(AmbiguityMonitor, SwitchesToTheAlternativeOnceItExplainsTheMapsBetterByTheMargin) {
  const LandmarkMap map = one_class_map(kSymmetric);
  const LandmarkLikelihood lik(map, LikelihoodOptions{});
  AmbiguityOptions o = checking();
  o.forgetting = 1.0;
  o.switch_margin = 15.0;
  AmbiguityMonitor monitor(map, o, 1);
  ASSERT_TRUE(monitor.active());
  const Pose2 truth{3.0, 3.0, 0.0};
  const Pose2 mirrored = monitor.self_similarities()[0] * truth;
  const PreparedObservations z = seen_from(lik, truth);
  const double main = lik.log_likelihood(z, mirrored.x, mirrored.y, mirrored.theta);
  ASSERT_FALSE(monitor.check(z, mirrored, main, lik).has_value());
  const double d = monitor.evidence()[0];
  ASSERT_GT(d, 1.0);
  const int switch_at = static_cast<int>(std::floor(o.switch_margin / d)) + 1;
  ASSERT_GE(switch_at, 2);
  for (int k = 2; k < switch_at; ++k) ASSERT_FALSE(monitor.check(z, mirrored, main, lik).has_value()) << k;
  const auto winner = monitor.check(z, mirrored, main, lik);
  ASSERT_TRUE(winner.has_value());
  EXPECT_GT(monitor.evidence()[0], o.switch_margin);
  const Pose2 expected = monitor.self_similarities()[0] * mirrored;  // the grid's centre
  EXPECT_EQ(*winner, expected);
  EXPECT_LT(std::hypot(winner->x - truth.x, winner->y - truth.y), 0.2);
  monitor.reset();
  EXPECT_EQ(monitor.evidence()[0], 0.0);
}

TEST(AmbiguityMonitor, StaysWhenTheMainBeliefExplainsTheMapsBetter) {
  const LandmarkMap map = one_class_map(kSymmetric);
  const LandmarkLikelihood lik(map, LikelihoodOptions{});
  AmbiguityMonitor monitor(map, checking(), 1);
  const Pose2 truth{3.0, 3.0, 0.0};
  const PreparedObservations z = seen_from(lik, truth);
  const double main = lik.log_likelihood(z, truth.x, truth.y, truth.theta);
  for (int k = 0; k < 100; ++k) ASSERT_FALSE(monitor.check(z, truth, main, lik).has_value());
  EXPECT_LT(monitor.evidence()[0], 0.0);
}

// With shadow clouds, the winner is where the alternative's own cloud has gathered; the shadows
// follow the odometry and draw from their own stream (same seed, same result).
TEST(AmbiguityMonitor, ShadowCloudsTrackTheAlternativeAndGiveItsMean) {
  const LandmarkMap map = one_class_map(kSymmetric);
  const LandmarkLikelihood lik(map, LikelihoodOptions{});
  AmbiguityOptions o = checking();
  o.shadow_particles = 300;
  auto run = [&](std::uint64_t seed) {
    AmbiguityMonitor monitor(map, o, seed);
    monitor.reset();  // as the filter does at initialization
    Pose2 truth{3.0, 3.0, 0.0};
    Pose2 mirrored = monitor.self_similarities()[0] * truth;
    for (int k = 0; k < 40; ++k) {
      const Pose2 turn{0.0, 0.0, 0.02};
      truth = truth * turn;
      mirrored = mirrored * turn;
      monitor.move(turn, 0.1);
      const PreparedObservations z = seen_from(lik, truth);
      const double main = lik.log_likelihood(z, mirrored.x, mirrored.y, mirrored.theta);
      if (const auto winner = monitor.check(z, mirrored, main, lik)) return std::make_pair(*winner, truth);
    }
    return std::make_pair(Pose2{-1e9, -1e9, 0.0}, truth);
  };
  const auto [winner, truth] = run(7);
  // Stated tolerance: the shadow cloud's mean within 0.15 m and 0.05 rad of the truth.
  EXPECT_LT(std::hypot(winner.x - truth.x, winner.y - truth.y), 0.15);
  EXPECT_LT(std::abs(wrap_angle(winner.theta - truth.theta)), 0.05);
  EXPECT_EQ(run(7).first, winner);
  EXPECT_NE(run(8).first, winner);  // the stream matters
}

TEST(AmbiguityMonitor, ValidationNamesTheField) {
  AmbiguityOptions o;
  o.switch_margin = 0.0;
  EXPECT_EQ(input_error_message([&] { o.validate(); }),
            "particle filter option ambiguity.switch_margin = 0 (must be > 0 and finite)");
  o = AmbiguityOptions{};
  o.forgetting = 1.5;
  EXPECT_NE(input_error_message([&] { AmbiguityMonitor(LandmarkMap{}, o, 1); }).find("ambiguity.forgetting"),
            std::string::npos);
  o = AmbiguityOptions{};
  o.max_hypotheses = 0;
  EXPECT_NE(input_error_message([&] { o.validate(); }).find("ambiguity.max_hypotheses"), std::string::npos);
  EXPECT_NO_THROW(AmbiguityOptions{}.validate());
}
