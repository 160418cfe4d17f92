// OdometryInput (hold-last, command delay, integration steps) and the filter's online turn-rate
// calibration.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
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
      local.push_back(LocalLandmark::from_range_bearing(map[i].class_id, p.norm() + 0.05 * rng.normal(),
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

// integrate_to() keeps the part of the motion that does not fill a step pending, so that looking
// at the odometry more often does not change the increments the filter gets (the Visual GPS
// component updates at its own times); flush() hands the remainder over.
TEST(OdometryInput, IntegrateToDoesNotCutStepsShort) {
  const auto map = one_landmark();
  ParticleFilterOptions po;
  po.global_particle_count = 64;
  po.seed = 5;
  auto make = [&] {
    ParticleFilter f(map, po);  // motion noise on: every predict() call draws, so the calls show
    f.initialize_around(PosePrior{Pose2{0, 0, 0}, 0.1, 0.05});
    return f;
  };
  auto feed = [](OdometryInput& in) {
    for (int k = 0; k < 40; ++k) in.add(0.05 * k, 0.8, 0.3 * std::sin(0.2 * k));
  };
  ParticleFilter once = make(), often = make();
  OdometryInputOptions o;
  o.max_step_s = 0.1;
  OdometryInput a(o), b(o);
  feed(a);
  feed(b);
  a.integrate_to(1.93, once);
  for (double t = 0.013; t < 1.93; t += 0.037) b.integrate_to(t, often);
  b.integrate_to(1.93, often);
  EXPECT_EQ(once.summary().predictions, 19u) << "19 full steps of 0.1 s, the last 0.03 s pending";
  EXPECT_EQ(often.summary().predictions, once.summary().predictions);
  EXPECT_NEAR(a.pending_dt_s(), 0.03, 1e-9);
  EXPECT_NEAR(a.pending_dt_s(), b.pending_dt_s(), 1e-12);
  EXPECT_NEAR(a.pending().x, b.pending().x, 1e-12);
  EXPECT_NEAR(a.pending().theta, b.pending().theta, 1e-12);
  // The same step boundaries and draws; the increments agree to rounding (an arc cut at the
  // intermediate times is composed from its pieces).
  const auto pa = once.particles(), pb = often.particles();
  for (std::size_t i = 0; i < pa.x.size(); ++i) {
    ASSERT_NEAR(pa.x[i], pb.x[i], 1e-12) << i;
    ASSERT_NEAR(pa.theta[i], pb.theta[i], 1e-12) << i;
  }
  a.flush(once);
  EXPECT_EQ(once.summary().predictions, 20u);
  EXPECT_EQ(a.pending_dt_s(), 0.0);
  EXPECT_EQ(a.pending(), Pose2{});
  // advance_to() is integrate_to() + flush().
  ParticleFilter third = make();
  OdometryInput c(o);
  feed(c);
  c.advance_to(1.93, third);
  for (std::size_t i = 0; i < pa.x.size(); ++i) ASSERT_EQ(third.particles().x[i], once.particles().x[i]) << i;
}

TEST(OdometryInput, CountsRejectedSamplesAndHoldExpirations) {
  const auto map = one_landmark();
  auto f = noiseless(map);
  OdometryInputOptions o;
  o.max_hold_s = 0.5;
  OdometryInput in(o);
  in.add(0.0, 1.0, 0.0);
  in.add(std::nan(""), 1.0, 0.0);
  in.add(0.2, 1.0, std::numeric_limits<double>::infinity());
  in.add(1.0, 0.0, 0.0);
  in.add(0.5, 1.0, 0.0);  // older than the previous sample
  in.add(2.0, 0.5, 0.1);
  in.advance_to(4.0, f);
  EXPECT_EQ(in.rejected_nonfinite(), 2u);
  EXPECT_EQ(in.rejected_out_of_order(), 1u);
  EXPECT_EQ(in.rejected_samples(), 3u);
  EXPECT_EQ(in.hold_expirations(), 2u) << "the 1 m/s command at 0.5 s and the turn at 2.5 s; the stop does not count";
  EXPECT_NEAR(f.estimate().pose.x, 0.5 + 0.25 * std::cos(0.025), 1e-3);
}
