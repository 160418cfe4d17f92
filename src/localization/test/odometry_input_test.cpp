// OdometryInput (hold-last, command delay, integration steps) and the filter's online turn-rate
// calibration.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/odometry_input.hpp"
#include "vtb/localization/particle_filter.hpp"

using namespace vtb;
using namespace vtb::localization;

namespace {

LandmarkMap one_landmark() {
  LandmarkMap map;
  map.add(1, "tube", 5.0, 0.0, 0, 0, 0, 0.1);
  return map;
}

// A filter whose particles all sit at the origin and move without noise: its estimate is the
// integrated odometry.
ParticleFilter noiseless(const LandmarkMap& map) {
  ParticleFilterOptions o;
  o.global_particle_count = 16;
  o.tracking_particle_count = 16;
  o.motion = MotionNoise{0, 0, 0, 0, 0, 0, 0};
  o.estimate_omega_scale = false;
  ParticleFilter f(map, o);
  f.initialize_around(PosePrior{Pose2{0, 0, 0}, 1e-9, 1e-9});
  return f;
}

}  // namespace

TEST(OdometryInput, DelaysCommandsAndHoldsTheLastOneAcrossGaps) {
  const auto map = one_landmark();
  auto f = noiseless(map);
  OdometryInputOptions o;
  o.command_delay_s = 0.25;
  OdometryInput in(o);
  in.add(0.0, 1.0, 0.0);  // 1 m/s from t = 0.25
  in.add(1.0, 1.0, 0.0);
  in.add(3.0, 0.0, 0.0);  // a 2 s gap: the command holds; stop from t = 3.25
  in.advance_to(0.25, f);
  EXPECT_NEAR(f.estimate().pose.x, 0.0, 1e-9);
  in.advance_to(2.25, f);
  EXPECT_NEAR(f.estimate().pose.x, 2.0, 1e-9);
  in.advance_to(10.0, f);
  EXPECT_NEAR(f.estimate().pose.x, 3.0, 1e-9);
  EXPECT_NEAR(*in.time(), 10.0, 1e-12);
  EXPECT_EQ(in.v_mps(), 0.0);
}

TEST(OdometryInput, MaxHoldStopsAStaleCommand) {
  const auto map = one_landmark();
  auto f = noiseless(map);
  OdometryInputOptions o;
  o.max_hold_s = 0.5;
  OdometryInput in(o);
  in.add(0.0, 1.0, 0.0);
  in.add(2.0, 1.0, 0.0);
  in.advance_to(2.5, f);
  EXPECT_NEAR(f.estimate().pose.x, 1.0, 1e-9);  // 0.5 s after t = 0 and 0.5 s after t = 2
}

TEST(OdometryInput, IntegratesArcsExactlyInBoundedSteps) {
  const auto map = one_landmark();
  auto f = noiseless(map);
  OdometryInput in;  // max_step 0.1 s
  in.add(0.0, 1.0, std::numbers::pi / 2);
  in.add(0.55, 1.0, std::numbers::pi / 2);  // a sample change in the middle of a step
  int steps = 0;
  in.advance_to(1.0, f, [&](double) { ++steps; });
  const auto e = f.estimate().pose;
  // Quarter circle of radius 2 / pi.
  EXPECT_NEAR(e.x, 2.0 / std::numbers::pi, 1e-9);
  EXPECT_NEAR(e.y, 2.0 / std::numbers::pi, 1e-9);
  EXPECT_NEAR(e.theta, std::numbers::pi / 2, 1e-9);
  EXPECT_EQ(steps, 10);
  // Ten full steps (plus at most a rounding remainder).
  EXPECT_GE(f.summary().predictions, 10U);
  EXPECT_LE(f.summary().predictions, 11U);
  // Older or non-finite samples are counted and ignored; bad options are input errors.
  in.add(0.5, 5.0, 0.0);
  in.add(2.0, std::nan(""), 0.0);
  EXPECT_EQ(in.rejected_samples(), 2U);
  OdometryInputOptions bad;
  bad.max_step_s = 0.0;
  EXPECT_THROW(OdometryInput{bad}, InputError);
}

TEST(ParticleFilter, CalibratesTheTurnRateOfTheOdometryOnline) {
  // A robot weaving among landmarks (a varying turn rate, so scale and bias are separable); its
  // odometry over-reports the turn rate by 1 / 0.92 and adds a bias. The calibration must find
  // both from the filter's own estimates.
  LandmarkMap map;
  for (int i = 0; i < 49; ++i)
    map.add(static_cast<std::uint32_t>(i + 1), "landmark" + std::to_string(i), -12.0 + 4.0 * (i % 7),
            -12.0 + 4.0 * (i / 7), 0, 0, 0, 0.01);
  ParticleFilterOptions o;
  o.global_particle_count = 5000;
  o.tracking_particle_count = 2000;
  o.seed = 3;
  o.estimate_omega_scale = false;
  o.turn_rate_calibration.estimate = true;
  ParticleFilter f(map, o);
  Pose2 truth{2.0, 0.0, std::numbers::pi / 2};
  f.initialize_around(PosePrior{truth, 0.1, 0.05});
  RandomStream rng(11);
  const double v = 0.2, scale = 0.92, bias = 0.004;
  for (int k = 0; k < 3000; ++k) {  // 300 s at 10 Hz, a local map every 0.5 s
    const double dt = 0.1;
    const double omega = 0.08 + 0.3 * std::sin(2.0 * std::numbers::pi * k * dt / 30.0);
    truth = truth * Pose2{v * dt * std::cos(0.5 * omega * dt), v * dt * std::sin(0.5 * omega * dt), omega * dt};
    f.predict(v, (omega - bias) / scale + 0.01 * rng.normal(), dt);
    if (k % 5 != 4) continue;
    LocalLandmarkMap local;
    const Pose2 inv = truth.inverse();
    for (std::size_t i = 0; i < map.size(); ++i) {
      const Vec2 p = inv * Vec2(map[i].x, map[i].y);
      const double b = std::atan2(p.y(), p.x());
      if (std::abs(b) > 0.6) continue;
      local.push_back(LandmarkObservation::from_range_bearing(map[i].class_id, p.norm() + 0.05 * rng.normal(),
                                                              b + 0.005 * rng.normal(), 0.05, 0.005));
    }
    (void)f.update(local);
  }
  const auto e = f.estimate();
  EXPECT_GT(f.summary().turn_rate_calibration_samples, 20U);
  // Stated tolerance: scale within 0.02, bias within 0.002 rad/s.
  EXPECT_NEAR(e.omega_scale, scale, 0.02);
  EXPECT_NEAR(e.omega_bias_radps, bias, 0.002);
  EXPECT_LT(std::hypot(e.pose.x - truth.x, e.pose.y - truth.y), 0.2);
}
