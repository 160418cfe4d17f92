#include <gtest/gtest.h>

#include <cmath>

#include "vtb/core/error.hpp"
#include "vtb/sensors/landmarks.hpp"

namespace vtb {
namespace {

TEST(LandmarkObservations, JsonRoundTrip) {
  LandmarkObservations v;
  v.landmarks.push_back(LandmarkObservation::from_range_bearing("tree", 5.0, 0.3, 0.05, 0.01));
  v.landmarks.back().identity = 7;
  v.landmarks.back().diameter_m = 0.4;
  const auto back = PayloadTraits<LandmarkObservations>::from_json(PayloadTraits<LandmarkObservations>::to_json(v));
  EXPECT_EQ(back, v);
  EXPECT_THROW(PayloadTraits<LandmarkObservations>::from_json(nlohmann::json{{"landmarks", 3}}), InputError);
}

TEST(LandmarkObservations, RangeBearingCovariance) {
  // Straight ahead: x variance = σr², y variance = (r σb)².
  const auto o = LandmarkObservation::from_range_bearing("rock", 10.0, 0.0, 0.1, 0.02);
  EXPECT_NEAR(o.x_m, 10.0, 1e-12);
  EXPECT_NEAR(o.covariance[0], 0.01, 1e-12);
  EXPECT_NEAR(o.covariance[3], 0.04, 1e-12);
  EXPECT_NEAR(o.covariance[1], 0.0, 1e-12);
  // To the left: the roles swap.
  const auto left = LandmarkObservation::from_range_bearing("rock", 10.0, std::numbers::pi / 2, 0.1, 0.02);
  EXPECT_NEAR(left.covariance[0], 0.04, 1e-12);
  EXPECT_NEAR(left.covariance[3], 0.01, 1e-12);
}

}  // namespace
}  // namespace vtb
