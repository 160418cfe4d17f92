#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "input_error_message.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/range_bias_learner.hpp"

using namespace vtb;
using namespace vtb::localization;
using vtb::localization::test::input_error_message;

namespace {

// Four landmarks of one class around the origin, well apart.
LandmarkMap four_landmarks() {
  LandmarkMap map;
  map.intern_class("tube");
  map.add(Landmark{1, 0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.02});
  map.add(Landmark{2, 0, 0.0, 8.0, 0.0, 0.0, 0.0, 0.02});
  map.add(Landmark{3, 0, -5.0, 1.0, 0.0, 0.0, 0.0, 0.02});
  map.add(Landmark{4, 0, 2.0, -7.0, 0.0, 0.0, 0.0, 0.02});
  return map;
}

// Range / bearing sightings of every landmark from `pose`, each range `bias[k]` too long, with noise.
PreparedObservations sightings(const LandmarkMap& map, const LandmarkLikelihood& lik, const Pose2& pose,
                               const std::vector<double>& bias, double sigma_range_m, RandomStream& rng) {
  std::vector<LocalLandmark> obs;
  const Pose2 inv = pose.inverse();
  for (std::size_t k = 0; k < map.size(); ++k) {
    const Vec2 p = inv * Vec2(map[k].x, map[k].y);
    obs.push_back(LocalLandmark::from_range_bearing(0, p.norm() + bias[k] + 0.02 * rng.normal(),
                                                          std::atan2(p.y(), p.x()), sigma_range_m, 0.01));
  }
  return lik.prepare(obs);
}

}  // namespace

TEST(RangeBiasLearner, ConvergesToAConstantInjectedBias) {
  const LandmarkMap map = four_landmarks();
  LandmarkLikelihood lik(map, LikelihoodOptions{});
  RangeBiasOptions o;
  o.estimate = true;
  RangeBiasLearner learner(o);
  const std::vector<double> injected = {0.3, -0.2, 0.0, 0.1};
  const Pose2 pose{0.5, 0.5, 0.3};
  RandomStream rng(21);
  const auto first = sightings(map, lik, pose, injected, 0.1, rng);
  const double before = lik.log_likelihood(first, pose.x, pose.y, pose.theta);
  for (int k = 0; k < 300; ++k) ASSERT_TRUE(learner.learn(sightings(map, lik, pose, injected, 0.1, rng), pose, 0.05, lik));
  ASSERT_EQ(learner.bias().size(), map.size());
  for (std::size_t k = 0; k < map.size(); ++k) {
    EXPECT_NEAR(learner.bias()[k], injected[k], 0.02) << "landmark " << k;  // noise 0.02 m per sighting
    EXPECT_EQ(learner.sightings()[k], 300u);
    EXPECT_EQ(lik.range_bias()[k], learner.bias()[k]);  // pushed into the likelihood
  }
  EXPECT_GT(lik.log_likelihood(first, pose.x, pose.y, pose.theta), before + 1.0);  // the biased sightings fit better
}

TEST(RangeBiasLearner, LearnsOnlyWhenEnabledAndTight) {
  const LandmarkMap map = four_landmarks();
  LandmarkLikelihood lik(map, LikelihoodOptions{});
  RandomStream rng(2);
  const Pose2 pose{0.0, 0.0, 0.0};
  const auto z = sightings(map, lik, pose, {0.3, 0.3, 0.3, 0.3}, 0.1, rng);
  RangeBiasLearner off{RangeBiasOptions{}};  // estimate = false by default
  EXPECT_FALSE(off.learn(z, pose, 0.05, lik));
  RangeBiasOptions o;
  o.estimate = true;
  RangeBiasLearner learner(o);
  EXPECT_FALSE(learner.learn(z, pose, o.max_spread_m, lik));  // spread not below the limit
  EXPECT_TRUE(learner.bias().empty());
  EXPECT_TRUE(lik.range_bias().empty());
  EXPECT_TRUE(learner.learn(z, pose, 0.5 * o.max_spread_m, lik));
}

TEST(RangeBiasLearner, ClampsAndSkipsLargeResiduals) {
  const LandmarkMap map = four_landmarks();
  RandomStream rng(4);
  const Pose2 pose{0.0, 0.0, 0.0};
  RangeBiasOptions o;
  o.estimate = true;
  o.max_abs_m = 0.2;
  o.max_residual_m = 0.5;
  {
    LandmarkLikelihood lik(map, LikelihoodOptions{});
    RangeBiasLearner learner(o);
    for (int k = 0; k < 100; ++k) (void)learner.learn(sightings(map, lik, pose, {0.45, 0, 0, 0}, 0.3, rng), pose, 0.05, lik);
    EXPECT_DOUBLE_EQ(learner.bias()[0], 0.2);  // clamped
  }
  {
    // 0.8 m too long: within the gate (sigma 0.3 m) but beyond max_residual_m: never used.
    LandmarkLikelihood lik(map, LikelihoodOptions{});
    RangeBiasLearner learner(o);
    for (int k = 0; k < 20; ++k) (void)learner.learn(sightings(map, lik, pose, {0.8, 0, 0, 0}, 0.3, rng), pose, 0.05, lik);
    EXPECT_EQ(learner.sightings()[0], 0u);
    EXPECT_EQ(learner.bias()[0], 0.0);
    EXPECT_EQ(learner.sightings()[1], 20u);
    o.max_residual_m = 1.0;  // the control: allowed, it is learned
    RangeBiasLearner wide(o);
    (void)wide.learn(sightings(map, lik, pose, {0.8, 0, 0, 0}, 0.3, rng), pose, 0.05, lik);
    EXPECT_EQ(wide.sightings()[0], 1u);
  }
}

TEST(RangeBiasLearner, ValidationNamesTheField) {
  RangeBiasOptions o;
  o.gain = 0.0;
  EXPECT_EQ(input_error_message([&] { o.validate(); }), "particle filter option range_bias.gain = 0 (must be in (0, 1])");
  o = RangeBiasOptions{};
  o.min_ratio = -1.0;
  EXPECT_NE(input_error_message([&] { RangeBiasLearner{o}; }).find("range_bias.min_ratio"), std::string::npos);
  EXPECT_NO_THROW(RangeBiasOptions{}.validate());
}
