// Range-noise fit on synthetic static scenes with known noise (fixed seeds).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "vtb/board/registry.hpp"
#include "vtb/core/error.hpp"
#include "vtb/errors/fit_noise.hpp"
#include "vtb/record/recording.hpp"

namespace {

using namespace vtb;
using namespace vtb::record;
using namespace vtb::errors;

Odometry still_at(double x, double v = 0.0) {
  Odometry o;
  o.pose.x = x;
  o.linear_velocity_mps = v;
  return o;
}

TEST(FitNoise, FindsStillStretchesLongEnough) {
  std::vector<std::pair<TimeNs, Odometry>> odo;
  const auto at = [](double s) { return seconds_to_ns(s); };
  for (int i = 0; i <= 30; ++i) odo.emplace_back(at(0.1 * i), still_at(0.0));          // 0..3 s still
  for (int i = 31; i <= 40; ++i) odo.emplace_back(at(0.1 * i), still_at(0.1 * (i - 30), 1.0));  // moving
  for (int i = 41; i <= 50; ++i) odo.emplace_back(at(0.1 * i), still_at(0.9));         // 1 s still: too short
  for (int i = 51; i <= 80; ++i) odo.emplace_back(at(0.1 * i), still_at(1.0 + 0.00001 * i));  // creeping: still
  for (int i = 81; i <= 110; ++i) odo.emplace_back(at(0.1 * i), still_at(2.0 + 0.01 * i));   // drifting pose
  FitNoiseOptions o;
  const auto stretches = find_still_stretches(odo, o);
  ASSERT_EQ(stretches.size(), 2u);
  EXPECT_EQ(stretches[0].start, 0);
  EXPECT_EQ(stretches[0].end, at(3.0));
  EXPECT_EQ(stretches[0].odometry_samples, 31u);
  EXPECT_EQ(stretches[1].start, at(5.1));
}

/// Scans of a static scene: per beam a true range, Gaussian noise, optional quantization and
/// dropouts.
std::vector<StaticScans> synthetic(double sigma, double quantum, double dropout, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<StaticScans> out;
  for (int stretch = 0; stretch < 4; ++stretch) {
    StaticScans scans(50, std::vector<float>(180));
    std::vector<double> truth(180);
    for (auto& t : truth) t = 0.5 + 15.0 * uniform(rng);
    for (auto& scan : scans) {
      for (std::size_t b = 0; b < scan.size(); ++b) {
        double r = truth[b] + noise(rng);
        if (quantum > 0.0) r = quantum * std::round(r / quantum);
        scan[b] = uniform(rng) < dropout ? LaserScan::kNoReturn : static_cast<float>(r);
      }
    }
    out.push_back(std::move(scans));
  }
  return out;
}

TEST(FitNoise, RecoversGaussianSigmaAndDropoutRate) {
  const NoiseFit fit = fit_static_scans(synthetic(0.02, 0.0, 0.05, 7), FitNoiseOptions{});
  EXPECT_EQ(fit.stretches_used, 4u);
  EXPECT_EQ(fit.scans_used, 200u);
  EXPECT_NEAR(fit.overall.sigma_mad_m, 0.02, 0.002);
  EXPECT_NEAR(fit.overall.sigma_m, 0.02, 0.001);
  EXPECT_NEAR(fit.overall.sigma_trimmed_m, 0.02, 0.001);
  EXPECT_NEAR(fit.dropout_rate, 0.05, 0.005);
  EXPECT_NEAR(fit.overall.mean_minus_median_m, 0.0, 0.002);
  EXPECT_GT(fit.flipping_beam_fraction, 0.9);
  std::uint64_t in_bins = 0;
  for (const auto& bin : fit.bins) in_bins += bin.stats.residuals;
  EXPECT_EQ(in_bins, fit.overall.residuals);
}

TEST(FitNoise, QuantizedReadingsDoNotCollapseTheRobustSigma) {
  // 1 cm steps with σ = 6 mm: more than half of the residuals are exactly 0.
  const NoiseFit fit = fit_static_scans(synthetic(0.006, 0.01, 0.0, 11), FitNoiseOptions{});
  EXPECT_NEAR(fit.resolution_m, 0.01, 1e-4);
  EXPECT_NEAR(fit.overall.sigma_mad_m, 0.006, 0.0015);
  EXPECT_NEAR(fit.overall.sigma_trimmed_m, 0.006, 0.001);
  EXPECT_DOUBLE_EQ(fit.dropout_rate, 0.0);
}

TEST(FitNoise, OutliersMoveThePlainSigmaNotTheRobustOnes) {
  auto data = synthetic(0.01, 0.0, 0.0, 3);
  for (auto& scans : data) {
    for (std::size_t i = 0; i < scans.size(); i += 10) scans[i][5] += 2.0F;  // a person walking by
  }
  const NoiseFit fit = fit_static_scans(data, FitNoiseOptions{});
  EXPECT_GT(fit.overall.sigma_m, 0.03);
  EXPECT_NEAR(fit.overall.sigma_mad_m, 0.01, 0.001);
  EXPECT_NEAR(fit.overall.sigma_trimmed_m, 0.01, 0.001);
}

TEST(FitNoise, WholeMethodOnARecording) {
  const auto path = std::filesystem::path(VTB_BINARY_DIR) / "test-output" / "fit-noise.mcap";
  std::filesystem::create_directories(path.parent_path());
  {
    RecordingWriter writer(path);
    const auto odo = writer.add_topic("odometry.odom", payload_type<Odometry>());
    const auto laser = writer.add_topic("laser.scan", payload_type<LaserScan>());
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 0.03);
    for (int i = 0; i < 100; ++i) {  // 10 s at 10 Hz; moving from 4 s to 6 s
      const double t = 0.1 * i;
      const bool moving = t > 4.0 && t < 6.0;
      writer.write(odo, make_sample(seconds_to_ns(t), Frame("odom"), still_at(t > 4.0 ? 1.0 : 0.0, moving ? 0.5 : 0.0)));
      LaserScan scan;
      scan.resize(90);
      for (std::size_t b = 0; b < 90; ++b) scan.range_m[b] = static_cast<float>(3.0 + 0.01 * static_cast<double>(b) + noise(rng));
      writer.write(laser, make_sample(seconds_to_ns(t + 0.05), Frame("laser"), scan));
    }
    writer.close();
  }
  Registry registry;
  register_board_types(registry);
  register_sensor_types(registry);
  RecordingReader reader(path, registry);
  const NoiseFit fit = fit_range_noise(reader, FitNoiseOptions{});
  EXPECT_EQ(fit.stretches.size(), 2u);
  EXPECT_EQ(fit.stretches_used, 2u);
  EXPECT_EQ(fit.scans_total, 100u);
  EXPECT_NEAR(fit.overall.sigma_m, 0.03, 0.003);
  EXPECT_NEAR(fit.overall.sigma_mad_m, 0.03, 0.004);

  FitNoiseOptions wrong;
  wrong.scan_topic = "laser.nope";
  EXPECT_THROW((void)fit_range_noise(reader, wrong), InputError);
  FitNoiseOptions too_long;
  too_long.min_still_s = 100.0;
  EXPECT_THROW((void)fit_range_noise(reader, too_long), InputError);
}

}  // namespace
