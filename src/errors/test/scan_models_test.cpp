// Laser scan error models, driven directly through process() with fixed seeds. Tolerances are
// multiples of the standard error (SE) of the estimate.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "test_support.hpp"
#include "vtb/core/error.hpp"
#include "vtb/errors/scan_models.hpp"

namespace vtb::errors {
namespace {

using nlohmann::json;
using test::flat_scan;
using test::make;
using test::sample;
using test::scan_of;
using test::stats_of;
using test::variance_se;

constexpr float kInf = LaserScan::kNoReturn;

TEST(RangeNoise, MeanAndVarianceWithRangeGrowthAndBias) {
  auto m = make<RangeNoise>({{"sigma_m", 0.01}, {"sigma_per_m", 0.002}, {"bias_m", 0.05}});
  const auto in = sample<LaserScan>(0, flat_scan(1000, 20.0F));
  std::vector<double> e;
  for (int k = 0; k < 20; ++k) {
    auto s = in;
    s.stamp = k * kNsPerSecond / 10;
    const auto out = m->process(s);
    ASSERT_TRUE(out && out->consistent());
    for (float r : out->range_m) e.push_back(double(r) - 20.0);
  }
  EXPECT_EQ(in->range_m[0], 20.0F) << "the input payload is never modified";
  const double sigma = 0.01 + 0.002 * 20.0;
  const auto s = stats_of(e);  // 20 000 beams; float rounding (~1e-6 m) is negligible
  EXPECT_NEAR(s.mean, 0.05, 4.0 * sigma / std::sqrt(double(e.size())));
  EXPECT_NEAR(s.variance, sigma * sigma, 4.0 * variance_se(sigma * sigma, e.size()));
}

TEST(RangeNoise, NoReturnStaysNoReturnAndDriftIsSharedByTheScan) {
  auto m = make<RangeNoise>({{"drift_sigma_m", 0.5}, {"drift_tau_s", 10.0}});
  auto scan = flat_scan(100, 10.0F);
  scan.range_m[3] = kInf;
  const auto out = m->process(sample<LaserScan>(0, scan));
  EXPECT_FALSE(out->has_return(3));
  // No white noise: every beam carries the same drift.
  for (std::size_t i = 0; i < out->size(); ++i) {
    if (i != 3) {
      EXPECT_EQ(out->range_m[i], out->range_m[0]);
    }
  }
  EXPECT_NE(out->range_m[0], 10.0F);
}

TEST(RangeNoise, SameSeedSameOutputDifferentSeedDifferent) {
  const json p = {{"sigma_m", 0.1}};
  const auto in = sample<LaserScan>(0, flat_scan(50, 10.0F));
  const auto a = make<RangeNoise>(p, 1)->process(in);
  const auto b = make<RangeNoise>(p, 1)->process(in);
  const auto c = make<RangeNoise>(p, 2)->process(in);
  EXPECT_EQ(*a, *b);
  EXPECT_NE(*a, *c);
}

TEST(RangeLimits, InvalidateOrClampAndIncidence) {
  auto scan = scan_of({0.2F, 1.0F, 5.0F, 12.0F, kInf, 3.0F});
  scan.incidence_rad[5] = 1.2F;
  auto inv = make<RangeLimits>({{"min_range_m", 0.5}, {"max_range_m", 10.0}, {"max_incidence_rad", 1.0}});
  const auto a = inv->process(sample<LaserScan>(0, scan));
  const std::vector<float> expected_a{kInf, 1.0F, 5.0F, kInf, kInf, kInf};
  EXPECT_EQ(a->range_m, expected_a);
  EXPECT_EQ(a->hit_class[0], HitClass::kNone);
  EXPECT_EQ(a->reflectivity[3], 0.0F);
  EXPECT_EQ(a->range_min_m, 0.5F);
  EXPECT_EQ(a->range_max_m, 10.0F);

  auto clamp = make<RangeLimits>(
      {{"min_range_m", 0.5}, {"max_range_m", 10.0}, {"max_incidence_rad", 1.0}, {"mode", "clamp"}});
  const auto b = clamp->process(sample<LaserScan>(0, scan));
  const std::vector<float> expected_b{0.5F, 1.0F, 5.0F, 10.0F, kInf, kInf};
  EXPECT_EQ(b->range_m, expected_b);
  EXPECT_EQ(b->hit_class[3], HitClass::kRock) << "a clamped return keeps what it hit";

  EXPECT_THROW(make<RangeLimits>({{"min_range_m", 5.0}, {"max_range_m", 1.0}}), InputError);
}

TEST(BeamDropout, PerBeamRate) {
  auto m = make<BeamDropout>({{"probability", 0.1}});
  std::size_t lost = 0;
  std::size_t total = 0;
  for (int k = 0; k < 20; ++k) {
    const auto out = m->process(sample<LaserScan>(k * kNsPerSecond / 10, flat_scan(1000, 10.0F)));
    ASSERT_TRUE(out);
    for (std::size_t i = 0; i < out->size(); ++i) lost += out->has_return(i) ? 0U : 1U;
    total += out->size();
  }
  const double p = 0.1;
  EXPECT_NEAR(double(lost) / double(total), p, 4.0 * std::sqrt(p * (1.0 - p) / double(total)));
  EXPECT_EQ(m->report()["beams_lost"], lost);
}

TEST(BeamDropout, BurstLossFractionIsRateTimesDurationOverOnePlus) {
  // Bursts: an alternating renewal process with mean up time U = 1/λ and mean burst D; the
  // long-run lost fraction of scans (sampled at 10 Hz) is λD/(1+λD) = 0.2/1.2, SE over a time T
  // sqrt(2U²D²/(T(U+D)³)) (the sampling adds a little; 4 SE).
  const double rate = 0.2;
  const double duration = 1.0;
  auto m = make<BeamDropout>({{"burst_rate_hz", rate}, {"burst_mean_duration_s", duration}});
  const auto in = flat_scan(1, 10.0F);
  const std::size_t n = 200000;  // 20 000 s at 10 Hz
  std::size_t lost = 0;
  for (std::size_t k = 0; k < n; ++k) {
    lost += m->process(sample<LaserScan>(static_cast<TimeNs>(k) * kNsPerSecond / 10, in)) ? 0U : 1U;
  }
  const double t_s = double(n) / 10.0;
  const double u = 1.0 / rate;
  const double se = std::sqrt(2.0 * u * u * duration * duration / (t_s * std::pow(u + duration, 3.0)));
  EXPECT_NEAR(double(lost) / double(n), rate * duration / (1.0 + rate * duration), 4.0 * se);

  auto empty = make<BeamDropout>({{"burst_rate_hz", 1000.0}, {"burst_mean_duration_s", 100.0}, {"burst_mode", "empty"}});
  const auto out = empty->process(sample<LaserScan>(kNsPerSecond, flat_scan(10, 5.0F)));
  ASSERT_TRUE(out);
  for (std::size_t i = 0; i < out->size(); ++i) EXPECT_FALSE(out->has_return(i));
}

std::vector<char> blocked_beams(const LaserScan& s) {
  std::vector<char> b(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) b[i] = s.has_return(i) ? 0 : 1;
  return b;
}

TEST(WindowDirt, MaskStaysPutBetweenFrames) {
  auto m = make<WindowDirt>({{"blotch_count", 5}, {"blotch_radius_rad", 0.1}});
  const auto scan = flat_scan(3600, 10.0F);
  const auto first = blocked_beams(*m->process(sample<LaserScan>(0, scan)));
  const double coverage = m->blocked_fraction();
  EXPECT_GT(coverage, 0.0);
  for (int k = 1; k < 10; ++k) {
    EXPECT_EQ(blocked_beams(*m->process(sample<LaserScan>(k * kNsPerSecond, scan))), first) << "frame " << k;
  }
  EXPECT_EQ(m->blocked_fraction(), coverage);
  // Another seed: another mask.
  auto other = make<WindowDirt>({{"blotch_count", 5}, {"blotch_radius_rad", 0.1}}, 43);
  EXPECT_NE(blocked_beams(*other->process(sample<LaserScan>(0, scan))), first);
}

TEST(WindowDirt, CoverageGrowsAsConfigured) {
  // One blotch on a 2D scan with beams 2π/3600 apart: it blocks 2r/Δaz beams (±2 at the edges);
  // after 10 s at 0.01 rad/s its radius is 0.1 rad larger: 0.2/Δaz ≈ 115 more beams.
  auto m = make<WindowDirt>({{"blotch_count", 1}, {"blotch_radius_rad", 0.05}, {"growth_rad_per_s", 0.01}});
  const auto scan = flat_scan(3600, 10.0F);
  const auto b0 = blocked_beams(*m->process(sample<LaserScan>(0, scan)));
  const auto b1 = blocked_beams(*m->process(sample<LaserScan>(10 * kNsPerSecond, scan)));
  std::size_t n0 = 0;
  std::size_t n1 = 0;
  for (std::size_t i = 0; i < b0.size(); ++i) {
    n0 += std::size_t(b0[i]);
    n1 += std::size_t(b1[i]);
    if (b0[i] != 0) {
      EXPECT_NE(b1[i], 0) << "a blocked beam stays blocked while the dirt grows";
    }
  }
  const double daz = 2.0 * std::numbers::pi / 3600.0;
  EXPECT_NEAR(double(n1 - n0), 0.2 / daz, 3.0);
  EXPECT_GT(n0, 0U);
}

TEST(WindowDirt, FixedSectorsAndWindowReturn) {
  auto m = make<WindowDirt>({{"sectors_rad", {0.0, 0.5}}, {"blocked_return", "window"}, {"window_range_m", 0.03}});
  const auto out = m->process(sample<LaserScan>(0, flat_scan(360, 10.0F)));
  for (std::size_t i = 0; i < out->size(); ++i) {
    const double az = double(out->azimuth_rad[i]);
    if (az >= 0.0 && az <= 0.5) {
      EXPECT_EQ(out->range_m[i], 0.03F) << az;
      EXPECT_EQ(out->hit_class[i], HitClass::kOther);
    } else if (az < -0.01 || az > 0.51) {
      EXPECT_EQ(out->range_m[i], 10.0F) << az;
    }
  }
  EXPECT_THROW(make<WindowDirt>({{"sectors_rad", {0.0}}}), InputError);
}

TEST(Reflectivity, ReturnProbabilityAndSigma) {
  auto m = make<ReflectivityErrors>({{"rho_min", 0.02}, {"rho_full", 0.2}, {"sigma0_m", 0.01}, {"gamma", 0.5}});
  EXPECT_DOUBLE_EQ(m->return_probability(0.5, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(m->return_probability(0.01, 0.0), 0.0);
  EXPECT_NEAR(m->return_probability(0.1, 0.0), 0.08 / 0.18, 1e-12);
  EXPECT_NEAR(m->return_probability(0.2, std::acos(0.5)), 0.08 / 0.18, 1e-12) << "grazing angles return less";
  EXPECT_NEAR(m->sigma_m(1.0, 0.0), 0.01, 1e-15);
  EXPECT_NEAR(m->sigma_m(0.5, std::acos(0.5)), 0.01 / std::sqrt(0.25), 1e-12);

  // Dark beams: return fraction; bright grazing beams: noise σ.
  std::size_t returned = 0;
  std::size_t total = 0;
  std::vector<double> e;
  auto dark = flat_scan(1000, 10.0F, HitClass::kRock, 0.1F);
  auto bright = flat_scan(1000, 10.0F, HitClass::kRock, 0.8F);
  for (auto& th : bright.incidence_rad) th = float(std::acos(0.5));  // s = 0.4: p = 1, σ = 0.01/sqrt(0.4)
  for (int k = 0; k < 20; ++k) {
    const auto d = m->process(sample<LaserScan>(0, dark));
    for (std::size_t i = 0; i < d->size(); ++i) returned += d->has_return(i) ? 1U : 0U;
    total += d->size();
    const auto b = m->process(sample<LaserScan>(0, bright));
    for (std::size_t i = 0; i < b->size(); ++i) {
      ASSERT_TRUE(b->has_return(i));
      e.push_back(double(b->range_m[i]) - 10.0);
    }
  }
  const double p = 0.08 / 0.18;
  EXPECT_NEAR(double(returned) / double(total), p, 4.0 * std::sqrt(p * (1.0 - p) / double(total)));
  const double var = 0.01 * 0.01 / 0.4;
  const auto s = stats_of(e);
  EXPECT_NEAR(s.variance, var, 4.0 * variance_se(var, e.size()) + 1e-11);  // + float rounding at 10 m
  EXPECT_NEAR(s.mean, 0.0, 4.0 * std::sqrt(var / double(e.size())));
}

TEST(ClassNoise, ParametersAppliedPerClass) {
  auto m = make<ClassNoise>({{"sigma_tree_m", 0.2}, {"dropout_tree", 0.3}, {"sigma_ground_m", 0.01}});
  auto scan = flat_scan(1000, 10.0F, HitClass::kGround);
  for (std::size_t i = 0; i < scan.size(); i += 2) scan.hit_class[i] = HitClass::kTree;
  scan.hit_class[1] = HitClass::kRock;  // rock: defaults (no error)
  std::vector<double> tree;
  std::vector<double> ground;
  std::size_t tree_total = 0;
  std::size_t tree_lost = 0;
  for (int k = 0; k < 40; ++k) {
    const auto out = m->process(sample<LaserScan>(0, scan));
    EXPECT_EQ(out->range_m[1], 10.0F);
    for (std::size_t i = 2; i < out->size(); ++i) {
      if (scan.hit_class[i] == HitClass::kTree) {
        ++tree_total;
        if (!out->has_return(i)) {
          ++tree_lost;
        } else {
          tree.push_back(double(out->range_m[i]) - 10.0);
        }
      } else {
        ASSERT_TRUE(out->has_return(i)) << "ground has no dropout";
        ground.push_back(double(out->range_m[i]) - 10.0);
      }
    }
  }
  EXPECT_NEAR(double(tree_lost) / double(tree_total), 0.3, 4.0 * std::sqrt(0.3 * 0.7 / double(tree_total)));
  EXPECT_NEAR(stats_of(tree).variance, 0.04, 4.0 * variance_se(0.04, tree.size()));
  EXPECT_NEAR(stats_of(ground).variance, 1e-4, 4.0 * variance_se(1e-4, ground.size()) + 1e-11);
}

TEST(ScanOps, MedianAndMovingAverageOnAHandMadeScan) {
  const auto scan = scan_of({1.0F, 1.0F, 5.0F, 1.0F, 2.0F, kInf, 3.0F, 4.0F});
  const auto med = median_filter(scan, 3);
  // windows: [1,1] [1,1,5] [1,5,1] [5,1,2] [1,2,-] (stays) [2,3] [3,4] ... even counts average the middle pair
  const std::vector<float> expected_med{1.0F, 1.0F, 1.0F, 2.0F, 1.5F, kInf, 3.5F, 3.5F};
  EXPECT_EQ(med.range_m, expected_med);
  const auto avg = moving_average(scan, 3);
  const std::vector<float> expected_avg{1.0F, 7.0F / 3.0F, 7.0F / 3.0F, 8.0F / 3.0F, 1.5F, kInf, 3.5F, 3.5F};
  for (std::size_t i = 0; i < scan.size(); ++i) EXPECT_FLOAT_EQ(avg.range_m[i], expected_avg[i]) << i;
  EXPECT_EQ(median_filter(scan, 1), scan);
  EXPECT_EQ(med.hit_class, scan.hit_class) << "only ranges change";
}

TEST(ScanOps, FiltersStayInARow) {
  auto scan = scan_of({1.0F, 1.0F, 9.0F, 9.0F});
  scan.elevation_rad = {0.0F, 0.0F, 0.1F, 0.1F};
  EXPECT_EQ(median_filter(scan, 3).range_m, scan.range_m);
  EXPECT_EQ(moving_average(scan, 3).range_m, scan.range_m);
  EXPECT_EQ(scan_rows(scan).size(), 2U);
}

TEST(MedianFilter, EvenWindowIsRejected) {
  EXPECT_THROW(make<MedianFilter>({{"window", 4}}), InputError);
  EXPECT_THROW(make<MovingAverage>({{"window", 2}}), InputError);
  auto m = make<MedianFilter>({{"window", 5}});
  const auto out = m->process(sample<LaserScan>(0, scan_of({1.0F, 2.0F, 9.0F, 3.0F, 4.0F})));
  EXPECT_EQ(out->range_m[2], 3.0F);
}

TEST(MixedPixels, RangeBetweenForegroundAndBackgroundAtJumps) {
  auto m = make<MixedPixels>({{"probability", 0.25}, {"jump_threshold_m", 1.0}});
  // One discontinuity (between beams 2 and 3), a small step (0.5 m) that is not one.
  const auto scan = scan_of({2.0F, 2.0F, 2.0F, 8.0F, 8.0F, 8.5F});
  const std::size_t frames = 10000;
  std::size_t mixed = 0;
  std::size_t fg = 0;
  for (std::size_t k = 0; k < frames; ++k) {
    const auto out = m->process(sample<LaserScan>(0, scan));
    std::size_t changed = 0;
    for (std::size_t i = 0; i < scan.size(); ++i) {
      if (out->range_m[i] == scan.range_m[i]) continue;
      ++changed;
      ASSERT_TRUE(i == 2 || i == 3) << "only the beams at the jump";
      EXPECT_GE(out->range_m[i], 2.0F);
      EXPECT_LE(out->range_m[i], 8.0F);
      EXPECT_EQ(out->hit_class[i], HitClass::kOther);
      fg += i == 2 ? 1U : 0U;
    }
    ASSERT_LE(changed, 1U);
    mixed += changed;
  }
  EXPECT_NEAR(double(mixed) / double(frames), 0.25, 4.0 * std::sqrt(0.25 * 0.75 / double(frames)));
  EXPECT_NEAR(double(fg) / double(mixed), 0.5, 4.0 * std::sqrt(0.25 / double(mixed)));
}

}  // namespace
}  // namespace vtb::errors
