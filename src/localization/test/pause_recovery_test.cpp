#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "input_error_message.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/pause_recovery.hpp"

using namespace vtb;
using namespace vtb::localization;
using vtb::localization::test::input_error_message;

namespace {

struct Cloud {
  std::vector<double> x, y, theta;
  Cloud(std::size_t n, const Pose2& at) : x(n, at.x), y(n, at.y), theta(n, at.theta) {}
  bool recover(const PauseRecovery& p, bool tracking, RandomStream& rng) { return p.recover(x, y, theta, tracking, rng); }
};

PauseRecoveryOptions options() {
  PauseRecoveryOptions o;
  o.min_pause_s = 10.0;
  o.sigma_heading_per_s = 0.004;
  o.max_sigma_heading_rad = 0.3;
  o.sigma_xy_per_m = 0.02;
  o.max_sigma_xy_m = 0.5;
  o.fraction = 0.3;
  return o;
}

// A pause of `seconds` at 1 m/s after an update at `pivot`.
PauseRecovery paused(const PauseRecoveryOptions& o, const Pose2& pivot, double seconds, bool tracking = true) {
  PauseRecovery p(o);
  p.on_update(pivot, tracking);
  for (int k = 0; k < static_cast<int>(seconds * 10.0 + 0.5); ++k) p.on_motion(Pose2{0.1, 0.0, 0.01}, 0.1);
  return p;
}

}  // namespace

TEST(PauseRecovery, CountsOdometryTimeAndDistanceSinceTheLastUpdate) {
  PauseRecovery p = paused(options(), Pose2{}, 12.0);
  EXPECT_NEAR(p.pause_s(), 12.0, 1e-9);
  EXPECT_NEAR(p.driven_m(), 12.0, 1e-9);
  p.on_update(Pose2{}, true);
  EXPECT_EQ(p.pause_s(), 0.0);
  EXPECT_EQ(p.driven_m(), 0.0);
}

TEST(PauseRecovery, DoesNothingBelowTheMinimumPauseOrWhenOff) {
  const Pose2 pivot{5.0, -2.0, 0.4};
  RandomStream rng(3);
  const RandomStream before = rng;
  auto untouched = [&](const PauseRecovery& p, bool tracking) {
    Cloud c(100, Pose2{6.0, -1.0, 0.5});
    const Cloud original = c;
    EXPECT_FALSE(c.recover(p, tracking, rng));
    EXPECT_EQ(c.x, original.x);
    EXPECT_EQ(c.theta, original.theta);
  };
  untouched(paused(options(), pivot, 9.9), true);                // too short
  untouched(paused(options(), pivot, 30.0), false);              // not tracking now
  untouched(paused(options(), pivot, 30.0, false), true);        // the pause did not start while tracking
  PauseRecoveryOptions off = options();
  off.min_pause_s = 0.0;
  untouched(paused(off, pivot, 30.0), true);                     // 0 = off
  PauseRecoveryOptions no_sigma = options();
  no_sigma.sigma_heading_per_s = 0.0;
  no_sigma.sigma_xy_per_m = 0.0;
  untouched(paused(no_sigma, pivot, 30.0), true);                // nothing to spread by
  RandomStream after = rng;
  RandomStream reference = before;
  EXPECT_EQ(after(), reference());  // no draws from the stream
}

TEST(PauseRecovery, SpreadsAboutTheFractionWithTheSigmasOfThePause) {
  const Pose2 pivot{5.0, -2.0, 0.4};
  const PauseRecoveryOptions o = options();
  const PauseRecovery p = paused(o, pivot, 20.0);  // 20 s, 20 m driven
  const std::size_t n = 20000;
  Cloud c(n, pivot);  // at the pivot the rotation moves nothing: the shift alone is seen
  RandomStream rng(11);
  ASSERT_TRUE(c.recover(p, true, rng));
  std::size_t moved = 0;
  double sum_dx2 = 0.0, sum_dh2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (c.x[i] == pivot.x && c.y[i] == pivot.y && c.theta[i] == pivot.theta) continue;
    ++moved;
    sum_dx2 += (c.x[i] - pivot.x) * (c.x[i] - pivot.x);
    const double dh = wrap_angle(c.theta[i] - pivot.theta);
    sum_dh2 += dh * dh;
  }
  // Binomial(20000, 0.3): sd 65; 5 sd.
  EXPECT_NEAR(static_cast<double>(moved), 0.3 * n, 325.0);
  const double sigma_xy = 0.02 * 20.0, sigma_h = 0.004 * 20.0;
  EXPECT_NEAR(std::sqrt(sum_dx2 / static_cast<double>(moved)), sigma_xy, 0.03 * sigma_xy);
  EXPECT_NEAR(std::sqrt(sum_dh2 / static_cast<double>(moved)), sigma_h, 0.03 * sigma_h);
}

TEST(PauseRecovery, RotatesAboutThePivotAndClampsTheSigmas) {
  const Pose2 pivot{0.0, 0.0, 0.0};
  PauseRecoveryOptions o = options();
  o.sigma_xy_per_m = 0.0;  // rotation only
  o.fraction = 1.0;
  o.max_sigma_heading_rad = 0.05;
  const PauseRecovery p = paused(o, pivot, 100.0);  // 0.4 rad unclamped
  Cloud c(5000, Pose2{10.0, 0.0, 0.2});
  RandomStream rng(5);
  ASSERT_TRUE(c.recover(p, true, rng));
  double sum_d2 = 0.0;
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    ASSERT_NEAR(std::hypot(c.x[i], c.y[i]), 10.0, 1e-9);  // on the circle about the pivot
    const double d = wrap_angle(c.theta[i] - 0.2);
    ASSERT_NEAR(std::atan2(c.y[i], c.x[i]), d, 1e-9);  // turned with the heading
    sum_d2 += d * d;
  }
  EXPECT_NEAR(std::sqrt(sum_d2 / 5000.0), 0.05, 0.003);  // the clamp
}

TEST(PauseRecovery, SameStreamSameSpread) {
  const PauseRecovery p = paused(options(), Pose2{1.0, 2.0, 0.3}, 25.0);
  Cloud a(500, Pose2{3.0, 1.0, 0.1}), b = a;
  RandomStream ra(9), rb(9);
  ASSERT_TRUE(a.recover(p, true, ra));
  ASSERT_TRUE(b.recover(p, true, rb));
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.theta, b.theta);
}

TEST(PauseRecovery, ValidationNamesTheField) {
  PauseRecoveryOptions o;
  o.fraction = 1.5;
  EXPECT_EQ(input_error_message([&] { o.validate(); }),
            "particle filter option pause_recovery.fraction = 1.5 (must be in [0, 1])");
  o = PauseRecoveryOptions{};
  o.max_sigma_xy_m = -1.0;
  EXPECT_NE(input_error_message([&] { PauseRecovery{o}; }).find("pause_recovery.max_sigma_xy_m"), std::string::npos);
  EXPECT_NO_THROW(PauseRecoveryOptions{}.validate());
}
