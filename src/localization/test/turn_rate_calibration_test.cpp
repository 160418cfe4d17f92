#include <gtest/gtest.h>

#include <cmath>

#include "input_error_message.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/turn_rate_calibration.hpp"

using namespace vtb;
using namespace vtb::localization;
using vtb::localization::test::input_error_message;

namespace {

TurnRateCalibrationOptions enabled() {
  TurnRateCalibrationOptions o;
  o.estimate = true;
  return o;
}

// Odometry that reports omega while the robot turns at scale * omega + bias; the filter's heading
// (the truth plus noise of sigma_heading) is given to the calibration every 0.5 s.
struct Drive {
  double scale = 1.0, bias_radps = 0.0, sigma_heading_rad = 0.01;
  double heading = 0.0, t = 0.0;
  RandomStream rng{31};
  std::size_t samples = 0;

  void run(TurnRateCalibration& cal, double seconds) {
    for (int k = 0; k < static_cast<int>(seconds * 10.0 + 0.5); ++k) {
      const double omega = 0.25 * std::sin(0.02 * t) + 0.05 * std::sin(0.13 * t);  // turns both ways
      cal.integrate(Pose2{0.1, 0.0, omega * 0.1}, 0.1);
      heading = wrap_angle(heading + (scale * omega + bias_radps) * 0.1);
      t += 0.1;
      if (k % 5 == 4 && cal.update(false, true, wrap_angle(heading + sigma_heading_rad * rng.normal()), 0.01))
        ++samples;
    }
  }
};

}  // namespace

TEST(TurnRateCalibration, RecoversAKnownScaleAndBias) {
  TurnRateCalibration cal(enabled(), 1.0);
  Drive drive;
  drive.scale = 1.06;
  drive.bias_radps = 0.004;
  drive.run(cal, 3000.0);
  EXPECT_GT(drive.samples, 100u);
  // Stated tolerance: 0.5 % of the scale, 0.0005 rad/s of the bias, with 0.01 rad heading noise.
  EXPECT_NEAR(cal.scale(), 1.06, 0.005);
  EXPECT_NEAR(cal.bias_radps(), 0.004, 0.0005);
  EXPECT_LT(cal.covariance()[0], 0.05 * 0.05);  // tighter than the prior
}

TEST(TurnRateCalibration, CalibratedIncrementUsesScaleAndBias) {
  TurnRateCalibration cal(enabled(), 1.0);
  const Pose2 delta{0.2, 0.01, 0.05};
  const Pose2 same = cal.calibrated(delta, 0.1);  // not calibrated yet: scale 1, bias 0
  EXPECT_EQ(same.x, delta.x);
  EXPECT_EQ(same.y, delta.y);
  EXPECT_EQ(same.theta, delta.theta);
  Drive drive;
  drive.scale = 1.1;
  drive.bias_radps = -0.003;
  drive.run(cal, 1000.0);
  const Pose2 c = cal.calibrated(delta, 0.1);
  EXPECT_DOUBLE_EQ(c.theta, cal.scale() * delta.theta + cal.bias_radps() * 0.1);
  EXPECT_NEAR(std::hypot(c.x, c.y), std::hypot(delta.x, delta.y), 1e-12);  // the chord keeps its length ...
  EXPECT_NEAR(wrap_angle(std::atan2(c.y, c.x) - std::atan2(delta.y, delta.x)), 0.5 * (c.theta - delta.theta),
              1e-12);  // ... and turns by half the extra turn
}

TEST(TurnRateCalibration, SamplesNeedConfidenceTrackingAndEnoughTurn) {
  TurnRateCalibration cal(enabled(), 1.0);
  EXPECT_FALSE(cal.update(false, true, 0.0, 0.01));  // the first confident update only starts a sample
  cal.integrate(Pose2{0.0, 0.0, 0.5}, 5.0);
  EXPECT_FALSE(cal.update(false, true, 0.5, 0.01));  // 0.5 rad in 5 s: too little turn, too short
  cal.integrate(Pose2{0.0, 0.0, 0.6}, 5.0);
  EXPECT_FALSE(cal.update(false, true, 1.1, 0.2));  // heading spread too wide
  EXPECT_TRUE(cal.update(false, true, 1.12, 0.01));  // 1.1 rad turned: a sample
  const double scale = cal.scale();
  cal.integrate(Pose2{0.0, 0.0, 1.2}, 5.0);
  EXPECT_FALSE(cal.update(true, true, 2.3, 0.01));  // a new belief drops the sample ...
  cal.integrate(Pose2{0.0, 0.0, 1.2}, 5.0);
  EXPECT_FALSE(cal.update(false, true, 3.5, 0.01));  // ... so this one only starts the next
  cal.integrate(Pose2{0.0, 0.0, 1.2}, 5.0);
  EXPECT_FALSE(cal.update(false, false, 4.7, 0.01));  // global search: dropped too
  cal.restart();
  cal.integrate(Pose2{0.0, 0.0, 1.2}, 5.0);  // not integrated: no sample has started
  EXPECT_FALSE(cal.update(false, true, 0.0, 0.01));
  cal.integrate(Pose2{0.0, 0.0, 1.2}, 5.0);
  EXPECT_FALSE(cal.update(false, true, 2.0, 0.01));  // 0.8 rad off the prediction: skipped
  EXPECT_EQ(cal.scale(), scale);
  cal.integrate(Pose2{0.0, 0.0, 0.1}, 20.0);  // the interval limit ends a sample with little turn
  EXPECT_TRUE(cal.update(false, true, 2.1, 0.01));
}

TEST(TurnRateCalibration, DisabledDoesNothing) {
  TurnRateCalibration cal(TurnRateCalibrationOptions{}, 1.02);
  EXPECT_FALSE(cal.enabled());
  Drive drive;
  drive.scale = 1.1;
  drive.run(cal, 200.0);
  EXPECT_EQ(drive.samples, 0u);
  EXPECT_EQ(cal.scale(), 1.02);  // the prior mean
  EXPECT_EQ(cal.bias_radps(), 0.0);
}

TEST(TurnRateCalibration, ValidationNamesTheField) {
  TurnRateCalibrationOptions o;
  o.forgetting = 0.0;
  EXPECT_EQ(input_error_message([&] { o.validate(); }),
            "particle filter option turn_rate_calibration.forgetting = 0 (must be in (0, 1])");
  o = TurnRateCalibrationOptions{};
  o.measurement_sigma_rad = 0.0;
  EXPECT_NE(input_error_message([&] { TurnRateCalibration{o}; }).find("turn_rate_calibration.measurement_sigma_rad"),
            std::string::npos);
  EXPECT_NE(input_error_message([&] { TurnRateCalibration(TurnRateCalibrationOptions{}, 0.0); }).find("omega_scale_mean"),
            std::string::npos);
  EXPECT_NO_THROW(TurnRateCalibrationOptions{}.validate());
}
