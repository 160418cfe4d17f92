// Error models on a board: bypass when disabled, chain order, a whole chain on a hand-made scan,
// timing (latency, jitter, drops), the --ideal helper, registration.

#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"
#include "vtb/errors/timing.hpp"

namespace vtb::errors {
namespace {

using test::board_from;
using test::run;
using test::scan_of;

constexpr float kInf = LaserScan::kNoReturn;

using ScanSource = test::Source<LaserScan>;
using ScanSink = test::Sink<LaserScan>;

/// A scenario: scan_source -> m1 -> m2 ... -> sink, with the given model types and params.
std::string chain(const std::vector<std::pair<std::string, std::string>>& models, double rate_hz = 10.0) {
  std::string y = "seed: 5\nduration: 1\ncomponents:\n  - name: src\n    type: test.scan_source\n    params: {rate_hz: " +
                  std::to_string(rate_hz) + "}\n";
  for (std::size_t k = 0; k < models.size(); ++k) {
    y += "  - name: m" + std::to_string(k) + "\n    type: " + models[k].first + "\n    params: {" + models[k].second + "}\n";
  }
  y += "  - name: sink\n    type: test.scan_sink\nconnections:\n";
  std::string from = "src";
  for (std::size_t k = 0; k < models.size(); ++k) {
    y += "  - " + from + ".out -> m" + std::to_string(k) + ".in\n";
    from = "m";
    from += std::to_string(k);  // not `"m" + std::to_string(k)`: GCC 12 -O3 -Wrestrict false positive (GCC bug 105329)
  }
  y += "  - " + from + ".out -> sink.in\n";
  return y;
}

std::vector<Sample<LaserScan>> run_chain(const std::vector<std::pair<std::string, std::string>>& models,
                                         const LaserScan& scan, double seconds = 0.5,
                                         const std::vector<std::string>& sets = {}) {
  auto board = board_from(chain(models), sets);
  static_cast<ScanSource&>(board->get("src")).value = scan;
  run(*board, seconds);
  return static_cast<ScanSink&>(board->get("sink")).samples;
}

TEST(ErrorBoard, EveryScanModelIsRegisteredWithPortsAndDocumentedParameters) {
  const auto& r = test::registry();
  std::size_t n = 0;
  for (const auto& type : r.component_types()) {
    if (!type.starts_with("error.")) continue;
    ++n;
    auto c = r.create(ComponentContext{"x", type, 1, nullptr});
    EXPECT_NE(c->find_input("in"), nullptr) << type;
    EXPECT_NE(c->find_output("out"), nullptr) << type;
    EXPECT_TRUE(c->has_bypass()) << type;
    EXPECT_EQ(c->find_input("in")->type().name, c->find_output("out")->type().name) << type;
    for (const auto& p : c->params()) EXPECT_FALSE(p->doc_text().empty()) << type << "." << p->name();
    EXPECT_NO_THROW((void)r.describe(type)) << type;
  }
  EXPECT_GE(n, 20U);
}

TEST(ErrorBoard, DisabledModelsPassTheSamePayloadsThrough) {
  const auto scan = test::flat_scan(100, 12.0F);
  const std::vector<std::pair<std::string, std::string>> models{
      {"error.range_noise", "sigma_m: 1.0, bias_m: 3"},
      {"error.range_limits", "max_range_m: 5"},
      {"error.beam_dropout", "probability: 0.5"},
      {"error.window_dirt", "blotch_count: 10"},
      {"error.reflectivity", "sigma0_m: 0.1"},
      {"error.class_noise", "sigma_ground_m: 0.3"},
      {"error.median_filter", "window: 5"},
      {"error.moving_average", "window: 5"},
      {"error.mixed_pixels", "probability: 1"},
      {"error.timing.laser_scan", "latency_s: 0.05, jitter_s: 0.01, drop_probability: 0.5"},
  };
  std::vector<std::string> sets;
  for (std::size_t k = 0; k < models.size(); ++k) sets.push_back("m" + std::to_string(k) + ".enabled=false");
  auto board = board_from(chain(models), sets);
  auto& src = static_cast<ScanSource&>(board->get("src"));
  src.value = scan;
  run(*board, 1.0);
  const auto& got = static_cast<ScanSink&>(board->get("sink")).samples;
  ASSERT_EQ(got.size(), src.published.size());
  ASSERT_EQ(got.size(), 11U);
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].payload, src.published[k].payload) << "the very same payload object";
    EXPECT_EQ(got[k].stamp, src.published[k].stamp);
    EXPECT_TRUE(got[k].frame == src.published[k].frame);
  }
  // And enabled, the same chain changes the data.
  auto on = board_from(chain(models));
  static_cast<ScanSource&>(on->get("src")).value = scan;
  run(*on, 1.0);
  const auto& changed = static_cast<ScanSink&>(on->get("sink")).samples;
  ASSERT_FALSE(changed.empty());
  EXPECT_NE(*changed.front().payload, scan);
}

TEST(ErrorBoard, IdealSwitchesAllErrorModelsOff) {
  Scenario s = parse_scenario(chain({{"error.range_noise", "sigma_m: 1.0"}, {"error.range_limits", "max_range_m: 5"}}),
                              "test.yaml");
  EXPECT_EQ(disable_error_models(s, test::registry()), 2U);
  ASSERT_EQ(s.overrides.size(), 2U);
  EXPECT_EQ(s.overrides[0].component, "m0");
  EXPECT_EQ(s.overrides[0].param, "enabled");
  Board board(s, test::registry());
  EXPECT_FALSE(board.get("m0").enabled());
  EXPECT_FALSE(board.get("m1").enabled());
  EXPECT_TRUE(board.get("src").enabled());
  static_cast<ScanSource&>(board.get("src")).value = scan_of({1.0F, 9.0F});
  run(board, 0.2);
  const auto& got = static_cast<ScanSink&>(board.get("sink")).samples;
  ASSERT_EQ(got.size(), 3U);
  EXPECT_EQ(got[0].payload, static_cast<ScanSource&>(board.get("src")).published[0].payload);
}

TEST(ErrorBoard, ChainOrderMatters) {
  // Bias +1 m and max range 10 m on a return at 9.5 m:
  // noise -> limits: 10.5 m is beyond the limit, the beam is invalid;
  // limits -> noise: 9.5 m passes, then becomes 10.5 m.
  const auto scan = scan_of({9.5F, 2.0F});
  const auto a = run_chain({{"error.range_noise", "bias_m: 1"}, {"error.range_limits", "max_range_m: 10"}}, scan);
  const auto b = run_chain({{"error.range_limits", "max_range_m: 10"}, {"error.range_noise", "bias_m: 1"}}, scan);
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  EXPECT_EQ(a[0]->range_m, (std::vector<float>{kInf, 3.0F}));
  EXPECT_EQ(b[0]->range_m, (std::vector<float>{10.5F, 3.0F}));
}

TEST(ErrorBoard, IdealNoiseLimitsMedianOnAHandMadeScan) {
  // ideal:   1.0  1.2  7.0  1.4  9.8  9.9  inf  2.0
  // +0.5 m:  1.5  1.7  7.5  1.9 10.3 10.4  inf  2.5    (σ = 0: exact)
  // ≤ 10 m:  1.5  1.7  7.5  1.9  inf  inf  inf  2.5
  // median3: 1.6  1.7  1.9  4.7  inf  inf  inf  2.5    (ends and gaps: median of the returns there)
  const auto scan = scan_of({1.0F, 1.2F, 7.0F, 1.4F, 9.8F, 9.9F, kInf, 2.0F});
  const auto out = run_chain({{"error.range_noise", "bias_m: 0.5"},
                              {"error.range_limits", "max_range_m: 10"},
                              {"error.median_filter", "window: 3"}},
                             scan);
  ASSERT_EQ(out.size(), 6U);
  const std::vector<float> expected{1.6F, 1.7F, 1.9F, 4.7F, kInf, kInf, kInf, 2.5F};
  for (const auto& s : out) {
    ASSERT_EQ(s->size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      if (std::isinf(expected[i])) {
        EXPECT_EQ(s->range_m[i], expected[i]) << i;
      } else {
        EXPECT_NEAR(s->range_m[i], expected[i], 1e-6F) << i;
      }
    }
    EXPECT_EQ(s->hit_class[4], HitClass::kNone);
    EXPECT_TRUE(s->consistent());
  }
  EXPECT_EQ(out[0].stamp, 0);
}

TEST(ErrorBoard, SameSeedBitIdenticalRuns) {
  const std::vector<std::pair<std::string, std::string>> models{
      {"error.range_noise", "sigma_m: 0.1, drift_sigma_m: 0.2"}, {"error.beam_dropout", "probability: 0.2"}};
  const auto scan = test::flat_scan(200, 10.0F);
  const auto a = run_chain(models, scan);
  const auto b = run_chain(models, scan);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(*a[k].payload, *b[k].payload);
}

TEST(Timing, LatencyDelaysDeliveryAndStamps) {
  for (const std::string mode : {"delayed", "measurement"}) {
    auto board = board_from(chain({{"error.timing.laser_scan", "latency_s: 0.25, stamp_mode: " + mode}}));
    auto& src = static_cast<ScanSource&>(board->get("src"));
    src.value = scan_of({1.0F});
    run(*board, 2.0);
    const auto& sink = static_cast<ScanSink&>(board->get("sink"));
    ASSERT_EQ(sink.samples.size(), 18U) << "stamps 0 .. 1.75 s are delivered by 2 s";
    for (std::size_t k = 0; k < sink.samples.size(); ++k) {
      EXPECT_EQ(sink.received_at[k], src.published[k].stamp + seconds_to_ns(0.25));
      EXPECT_EQ(sink.samples[k].stamp, src.published[k].stamp + (mode == "delayed" ? seconds_to_ns(0.25) : 0));
      EXPECT_EQ(sink.samples[k].payload, src.published[k].payload);
    }
    EXPECT_EQ(board->get("m0").report()["pending"], 3);
  }
}

TEST(Timing, ZeroLatencyDeliversInTheSameInstant) {
  auto board = board_from(chain({{"error.timing.laser_scan", "rate_hz: 1"}}));
  static_cast<ScanSource&>(board->get("src")).value = scan_of({1.0F});
  run(*board, 1.0);
  const auto& sink = static_cast<ScanSink&>(board->get("sink"));
  ASSERT_EQ(sink.samples.size(), 11U);
  for (std::size_t k = 0; k < sink.samples.size(); ++k) EXPECT_EQ(sink.received_at[k], sink.samples[k].stamp);
}

TEST(Timing, JitterAndDropStatistics) {
  // 10 000 samples at 1 kHz; jitter σ = 0.2 ms, drops p = 0.2 (4 SE).
  auto board = board_from(chain({{"error.timing.laser_scan", "jitter_s: 0.0002, drop_probability: 0.2"}}, 1000.0));
  auto& src = static_cast<ScanSource&>(board->get("src"));
  src.value = scan_of({1.0F});
  run(*board, 9.999);
  const auto& sink = static_cast<ScanSink&>(board->get("sink"));
  const std::size_t n = src.published.size();
  ASSERT_EQ(n, 10000U);
  EXPECT_NEAR(1.0 - double(sink.samples.size()) / double(n), 0.2, 4.0 * std::sqrt(0.2 * 0.8 / double(n)));
  std::vector<double> e;
  for (std::size_t k = 0; k < sink.samples.size(); ++k) {
    e.push_back(ns_to_seconds(sink.samples[k].stamp - sink.received_at[k]));  // delivered at the true stamp
  }
  const auto s = test::stats_of(e);
  EXPECT_NEAR(s.mean, 0.0, 4.0 * 0.0002 / std::sqrt(double(e.size())));
  EXPECT_NEAR(s.variance, 4e-8, 4.0 * test::variance_se(4e-8, e.size()) + 1e-15);  // + ns rounding
}

}  // namespace
}  // namespace vtb::errors
