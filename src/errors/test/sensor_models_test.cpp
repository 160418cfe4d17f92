// GPS, compass, odometry, IMU and scalar error models, through process() with fixed seeds.
// Tolerances are multiples of the standard error (SE).

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "test_support.hpp"
#include "vtb/core/error.hpp"
#include "vtb/errors/sensor_models.hpp"

namespace vtb::errors {
namespace {

using test::make;
using test::sample;
using test::stats_of;
using test::variance_se;

GpsFix fix_at(double x, double y, double z) {
  GpsFix f;
  f.status = GpsFix::Status::kFix;
  f.position = {x, y, z};
  return f;
}

TEST(Gps, WhiteNoiseAndReportedCovariance) {
  auto m = make<GpsErrors>({{"sigma_horizontal_m", 2.0}, {"sigma_vertical_m", 4.0}});
  std::vector<double> ex;
  std::vector<double> ez;
  const std::size_t n = 20000;
  for (std::size_t k = 0; k < n; ++k) {
    const auto out = m->process(sample<GpsFix>(static_cast<TimeNs>(k) * kNsPerSecond, fix_at(100.0, 200.0, 5.0)));
    ASSERT_TRUE(out);
    ex.push_back(out->position[0] - 100.0);
    ez.push_back(out->position[2] - 5.0);
    EXPECT_EQ(out->covariance[0], 4.0);
    EXPECT_EQ(out->covariance[8], 16.0);
  }
  EXPECT_NEAR(stats_of(ex).mean, 0.0, 4.0 * 2.0 / std::sqrt(double(n)));
  EXPECT_NEAR(stats_of(ex).variance, 4.0, 4.0 * variance_se(4.0, n));
  EXPECT_NEAR(stats_of(ez).variance, 16.0, 4.0 * variance_se(16.0, n));
}

TEST(Gps, OutageFractionAndMultipathJumpStatistics) {
  // Outages: λ = 0.01/s, D = 20 s: fraction λD/(1+λD) = 1/6, SE over T sqrt(2U²D²/(T(U+D)³)).
  // Multipath: λ = 0.005/s, D = 10 s: fraction 0.05/1.05 of the fixes; each episode a constant
  // jump N(0, 20²) per horizontal axis.
  const double t_s = 200000.0;
  auto m = make<GpsErrors>({{"outage_rate_hz", 0.01},
                            {"outage_mean_duration_s", 20.0},
                            {"multipath_rate_hz", 0.005},
                            {"multipath_mean_duration_s", 10.0},
                            {"multipath_sigma_m", 20.0}});
  const auto n = static_cast<std::size_t>(t_s);
  std::size_t outages = 0;
  std::size_t multipath = 0;
  std::vector<double> jumps;
  double last_jump = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const auto out = m->process(sample<GpsFix>(static_cast<TimeNs>(k) * kNsPerSecond, fix_at(10.0, 20.0, 0.0)));
    ASSERT_TRUE(out);
    if (out->status == GpsFix::Status::kNoFix) {
      ++outages;
      EXPECT_EQ(out->position[0], 0.0) << "no position without a fix";
      continue;
    }
    const double jx = out->position[0] - 10.0;
    const double jy = out->position[1] - 20.0;
    if (jx != 0.0 || jy != 0.0) {
      ++multipath;
      if (jx != last_jump) jumps.push_back(jx);
      last_jump = jx;
    } else {
      last_jump = 0.0;
    }
  }
  auto se_fraction = [&](double rate, double d) {
    const double u = 1.0 / rate;
    return std::sqrt(2.0 * u * u * d * d / (t_s * std::pow(u + d, 3.0)));
  };
  EXPECT_NEAR(double(outages) / double(n), 0.2 / 1.2, 4.0 * se_fraction(0.01, 20.0));
  EXPECT_NEAR(double(multipath) / double(n - outages), 0.05 / 1.05, 4.0 * se_fraction(0.005, 10.0) * 1.1);
  ASSERT_GT(jumps.size(), 500U);
  const auto s = stats_of(jumps);
  EXPECT_NEAR(s.mean, 0.0, 4.0 * 20.0 / std::sqrt(double(jumps.size())));
  EXPECT_NEAR(std::sqrt(s.variance), 20.0, 4.0 * 20.0 / std::sqrt(2.0 * double(jumps.size())));
  EXPECT_EQ(m->report()["outage_fixes"], outages);
}

TEST(Gps, DropModeAndNoFixInput) {
  auto m = make<GpsErrors>({{"outage_rate_hz", 1000.0}, {"outage_mean_duration_s", 1e6}, {"outage_mode", "drop"}});
  EXPECT_FALSE(m->process(sample<GpsFix>(kNsPerSecond, fix_at(1.0, 2.0, 3.0))));
  auto n = make<GpsErrors>({{"sigma_horizontal_m", 1.0}});
  const GpsFix none;
  EXPECT_EQ(*n->process(sample<GpsFix>(0, none)), none) << "a no-fix input is passed on as it is";
}

TEST(Compass, BiasNoiseWrapAndSine) {
  auto m = make<CompassErrors>({{"sigma_rad", 0.02}, {"bias_rad", 0.1}});
  std::vector<double> e;
  const std::size_t n = 20000;
  for (std::size_t k = 0; k < n; ++k) {
    CompassHeading h{3.1, 0.0};
    const auto out = m->process(sample<CompassHeading>(static_cast<TimeNs>(k) * kNsPerSecond / 10, h));
    EXPECT_LE(out->heading_rad, std::numbers::pi);
    EXPECT_NEAR(out->variance_rad2, 0.0004, 1e-15);
    e.push_back(wrap_angle(out->heading_rad - 3.1));
  }
  EXPECT_NEAR(stats_of(e).mean, 0.1, 4.0 * 0.02 / std::sqrt(double(n)));
  EXPECT_NEAR(stats_of(e).variance, 0.0004, 4.0 * variance_se(0.0004, n));

  auto sine = make<CompassErrors>({{"sine_amplitude_rad", 0.3}, {"sine_period_s", 10.0}});
  double lo = 1.0;
  double hi = -1.0;
  for (int k = 0; k < 1000; ++k) {
    const double d = sine->process(sample<CompassHeading>(k * kNsPerSecond / 100, CompassHeading{}))->heading_rad;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  EXPECT_NEAR(hi, 0.3, 1e-3);
  EXPECT_NEAR(lo, -0.3, 1e-3);
}

TEST(Compass, BiasStepsArePiecewiseConstant) {
  auto m = make<CompassErrors>({{"step_rate_hz", 0.1}, {"step_sigma_rad", 0.2}});
  std::map<double, int> levels;
  for (int k = 0; k < 10000; ++k) {
    ++levels[m->process(sample<CompassHeading>(k * kNsPerSecond / 10, CompassHeading{}))->heading_rad];
  }
  // 1000 s at 0.1 steps/s: about 100 levels (Poisson, SE 10).
  EXPECT_NEAR(double(levels.size()), 101.0, 40.0);
}

TEST(Odometry, ScaleErrorAndHeadingRateBiasOnTheIntegratedPose) {
  // Straight drive at 1 m/s for 10 s, 100 Hz. With scale 0.1 and yaw-rate bias 0.05 rad/s the
  // corrupted odometry drives an arc: v' = 1.1, ω' = 0.05, θ = 0.5 rad after 10 s,
  // x = v'/ω' sin θ, y = v'/ω' (1 − cos θ), distance 11 m (the arc integration is exact).
  auto m = make<OdometryErrors>({{"scale_error", 0.1}, {"heading_rate_bias_radps", 0.05}});
  Odometry ideal;
  ideal.linear_velocity_mps = 1.0;
  std::optional<Odometry> out;
  for (int k = 0; k <= 1000; ++k) {
    ideal.pose = Pose2{0.01 * k, 0.0, 0.0};
    ideal.distance_m = 0.01 * k;
    out = m->process(sample<Odometry>(k * kNsPerSecond / 100, ideal));
  }
  EXPECT_DOUBLE_EQ(out->linear_velocity_mps, 1.1);
  EXPECT_DOUBLE_EQ(out->angular_velocity_radps, 0.05);
  EXPECT_NEAR(out->pose.theta, 0.5, 1e-12);
  EXPECT_NEAR(out->pose.x, 22.0 * std::sin(0.5), 1e-9);
  EXPECT_NEAR(out->pose.y, 22.0 * (1.0 - std::cos(0.5)), 1e-9);
  EXPECT_NEAR(out->distance_m, 11.0, 1e-9);

  auto none = make<OdometryErrors>();
  ideal.pose = Pose2{1.0, 2.0, 0.3};
  EXPECT_EQ(none->process(sample<Odometry>(0, ideal))->pose, ideal.pose) << "the first pose is the start";
}

TEST(Imu, WhiteNoiseDensityAndBiasPerAxisIndependent) {
  // Density 0.01 rad/s/√Hz at 100 Hz: σ = 0.1 rad/s per sample; biases differ per axis.
  auto m = make<ImuErrors>({{"gyro_noise_density_radps_per_sqrt_hz", 0.01},
                            {"gyro_bias_radps", {0.01, -0.02, 0.03}},
                            {"accel_noise_density_mps2_per_sqrt_hz", 0.002}});
  std::array<std::vector<double>, 3> g;
  std::vector<double> ax;
  const std::size_t n = 20000;
  for (std::size_t k = 0; k < n; ++k) {
    ImuSample s;
    s.specific_force_mps2 = {0.0, 0.0, 9.81};
    const auto out = m->process(sample<ImuSample>(static_cast<TimeNs>(k) * kNsPerSecond / 100, s));
    for (std::size_t a = 0; a < 3; ++a) g[a].push_back(out->angular_velocity_radps[a]);
    ax.push_back(out->specific_force_mps2[0]);
  }
  const std::array<double, 3> bias{0.01, -0.02, 0.03};
  for (std::size_t a = 0; a < 3; ++a) {
    const auto s = stats_of(g[a]);
    EXPECT_NEAR(s.mean, bias[a], 4.0 * 0.1 / std::sqrt(double(n))) << "axis " << a;
    EXPECT_NEAR(s.variance, 0.01, 4.0 * variance_se(0.01, n)) << "axis " << a;
  }
  EXPECT_NEAR(stats_of(ax).variance, 0.0004, 4.0 * variance_se(0.0004, n));
  // Independent axes: the sample correlation of x and y has SE 1/√n.
  const auto sx = stats_of(g[0]);
  const auto sy = stats_of(g[1]);
  double c = 0.0;
  for (std::size_t k = 0; k < n; ++k) c += (g[0][k] - sx.mean) * (g[1][k] - sy.mean);
  EXPECT_NEAR(c / double(n - 1) / std::sqrt(sx.variance * sy.variance), 0.0, 4.0 / std::sqrt(double(n)));
  EXPECT_THROW(make<ImuErrors>({{"gyro_bias_radps", {0.1}}}), InputError);
}

TEST(Imu, BiasInstabilityIsGaussMarkov) {
  // Only the Gauss–Markov bias: lag-10 autocorrelation e^{-10Δt/τ} (SE from Bartlett, 4 SE).
  const double tau = 5.0;
  const double dt = 0.01;
  auto m = make<ImuErrors>({{"gyro_drift_sigma_radps", 0.001}, {"gyro_drift_tau_s", tau}});
  const std::size_t n = 100000;
  std::vector<double> x;
  for (std::size_t k = 0; k < n; ++k) {
    x.push_back(m->process(sample<ImuSample>(static_cast<TimeNs>(k) * kNsPerSecond / 100, ImuSample{}))
                    ->angular_velocity_radps[2]);
  }
  const auto s = stats_of(x);
  const std::size_t lag = 100;  // 1 s
  double c = 0.0;
  for (std::size_t k = 0; k + lag < n; ++k) c += (x[k] - s.mean) * (x[k + lag] - s.mean);
  const double rho = c / double(n - lag) / s.variance;
  const double phi = std::exp(-dt / tau);
  const double p2k = std::pow(phi, 2.0 * double(lag));
  const double se = std::sqrt(((1.0 + phi * phi) * (1.0 - p2k) / (1.0 - phi * phi) - 2.0 * double(lag) * p2k) / double(n));
  EXPECT_NEAR(rho, std::exp(-1.0 / tau), 4.0 * se);
}

TEST(ScalarNoise, AllTermsThroughParameters) {
  auto m = make<ScalarNoise>({{"sigma", 0.5}, {"bias", -1.0}, {"resolution", 0.25}});
  std::vector<double> e;
  for (int k = 0; k < 20000; ++k) {
    const double y = m->process(sample<Scalar>(k * kNsPerSecond, Scalar{3.0}))->value;
    EXPECT_NEAR(std::remainder(y, 0.25), 0.0, 1e-12);
    e.push_back(y - 3.0);
  }
  // Quantization adds res²/12 to the variance (Sheppard's correction; exact enough for σ ≫ res).
  const double var = 0.25 + 0.0625 / 12.0;
  EXPECT_NEAR(stats_of(e).mean, -1.0, 4.0 * std::sqrt(var / 20000.0));
  EXPECT_NEAR(stats_of(e).variance, var, 4.0 * variance_se(var, 20000));
}

}  // namespace
}  // namespace vtb::errors
