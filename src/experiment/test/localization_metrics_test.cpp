// experiment.localization_metrics on a small board: a synthetic truth (a circle at 1 m/s) and a
// noisy estimate of it from a fixed-seed stream; the metrics find the injected noise.

#include "vtb/experiment/localization_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "vtb/board/board.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/experiment/register.hpp"

namespace vtb::experiment {
namespace {

constexpr double kRadius = 10.0;  // m, at 1 m/s

Pose3DWithCovariance circle_pose(double t_s) {
  const double th = t_s / kRadius;
  Pose3DWithCovariance p;
  p.position = {kRadius * std::sin(th), kRadius * (1.0 - std::cos(th)), 0.0};
  p.orientation = {std::cos(th / 2.0), 0.0, 0.0, std::sin(th / 2.0)};
  return p;
}

/// The truth on the circle at its rate; with burst_ticks > 1 it holds samples back and publishes
/// them in bursts, stamped at their own times (like a recording whose truth arrives late).
class CircleTruth final : public Component {
 public:
  explicit CircleTruth(const ComponentContext& ctx) : Component(ctx) { periodic(25.0); }
  void tick(TimeNs now) override {
    held_.push_back(now);
    if (static_cast<std::int64_t>(held_.size()) < burst_.value()) return;
    for (const TimeNs t : held_) out_.publish(t, circle_pose(ns_to_seconds(t)));
    held_.clear();
  }
  Output<Pose3DWithCovariance>& out_ = output<Pose3DWithCovariance>("truth", "truth pose", "map");
  Param<std::int64_t>& burst_ = param("burst_ticks", 1).doc("ticks per burst");
  std::vector<TimeNs> held_;
};

/// The truth + N(0, sigma^2) per axis (and heading noise), searching (kNoFix) for the first
/// search_s seconds, with an honest covariance.
class NoisyEstimate final : public Component {
 public:
  explicit NoisyEstimate(const ComponentContext& ctx) : Component(ctx) { periodic(10.0); }
  void tick(TimeNs now) override {
    const double t = ns_to_seconds(now);
    const auto truth = circle_pose(t);
    const double s = sigma_.value();
    GpsFix f;
    f.status = t < search_.value() ? GpsFix::Status::kNoFix : GpsFix::Status::kEstimate;
    f.position = {truth.position[0] + rng().normal(0.0, s), truth.position[1] + rng().normal(0.0, s), 0.0};
    f.covariance = {s * s, 0.0, 0.0, 0.0, s * s, 0.0, 0.0, 0.0, 1.0};
    f.has_heading = true;
    f.heading_rad = t / kRadius + rng().normal(0.0, 0.05);
    f.heading_variance_rad2 = 0.05 * 0.05;
    out_.publish(now, f);
  }
  Output<GpsFix>& out_ = output<GpsFix>("fix", "estimate", "map");
  Param<double>& sigma_ = param<double>("sigma_m", 0.3).doc("noise");
  Param<double>& search_ = param<double>("search_s", 2.0).doc("searching time");
};

Registry registry() {
  Registry r;
  register_board_types(r);
  register_sensor_types(r);
  register_experiment_types(r);
  r.add_component<CircleTruth>("test.circle_truth", ComponentKind::kUtility, "truth");
  r.add_component<NoisyEstimate>("test.noisy_estimate", ComponentKind::kUtility, "estimate");
  return r;
}

struct RunResult {
  std::unique_ptr<Board> board;
  nlohmann::json report;
  std::shared_ptr<std::vector<TraceRow>> rows = std::make_shared<std::vector<TraceRow>>();  // on_trace_row
};

RunResult run(const std::string& extra_params = "", double seconds = 60.0, int burst = 1) {
  static const Registry r = registry();
  const std::string yaml =
      "seed: 21\nduration: 60\ncomponents:\n"
      "  - {name: truth, type: test.circle_truth, params: {burst_ticks: " + std::to_string(burst) + "}}\n"
      "  - {name: vgps, type: test.noisy_estimate}\n"
      "  - {name: score, type: experiment.localization_metrics" + extra_params + "}\n"
      "connections:\n  - vgps.fix -> score.estimate\n  - truth.truth -> score.truth\n";
  RunResult out;
  out.board = std::make_unique<Board>(parse_scenario(yaml, "t.yaml"), r);
  static_cast<LocalizationMetricsComponent&>(out.board->get("score"))
      .on_trace_row([rows = out.rows](const TraceRow& row) { rows->push_back(row); });
  SchedulerOptions o;
  o.duration = seconds_to_ns(seconds);
  Scheduler(*out.board, o).run();
  out.report = out.board->get("score").report();
  return out;
}

TEST(LocalizationMetricsComponent, FindsTheInjectedNoise) {
  const RunResult r = run();
  const auto& m = r.report.at("metrics");
  // 2D error of N(0, 0.3^2) per axis: RMS = 0.3 * sqrt(2) = 0.424 m; ~580 samples give a 2 %
  // standard error, the tolerance is 8 %.
  EXPECT_NEAR(m.at("ate_rmse_m").get<double>(), 0.3 * std::sqrt(2.0), 0.08 * 0.3 * std::sqrt(2.0)) << m.dump(2);
  // Median of a Rayleigh(0.3) error: 0.3 * sqrt(2 ln 2) = 0.353 m.
  EXPECT_NEAR(m.at("median_error_m").get<double>(), 0.3 * std::sqrt(2.0 * std::log(2.0)), 0.03);
  EXPECT_NEAR(m.at("heading_rmse_rad").get<double>(), 0.05, 0.005);
  // Honest covariance: NEES ~ chi-square(2), mean 2 (standard error 0.08).
  EXPECT_NEAR(m.at("nees_mean").get<double>(), 2.0, 0.3);
  // Searching for the first 2 s (samples at 0.0 .. 1.9 s), tracking from 2.0 s to 60 s.
  EXPECT_NEAR(m.at("convergence_time_s").get<double>(), 2.0, 1e-9);
  const double span = 60.0;  // the first to the last estimate
  EXPECT_NEAR(m.at("converged_fraction").get<double>(), (span - 2.0) / span, 1e-9);
  EXPECT_NEAR(m.at("mode_fraction_search").get<double>(), 2.0 / span, 1e-9);
  // Relative errors over 10 m: the difference of two independent position errors (RMS
  // 0.3 * 2 = 0.6 m) and the heading error at the pair's start turning the 9.59 m chord
  // (0.05 * 9.59 = 0.48 m): sqrt(0.6^2 + 0.48^2) = 0.768 m.
  const double chord = 2.0 * kRadius * std::sin(0.5);
  EXPECT_NEAR(m.at("rpe_10m_rmse_m").get<double>(), std::hypot(0.6, 0.05 * chord), 0.06);
  EXPECT_EQ(m.at("estimate_samples").get<int>(), 601);
  EXPECT_FALSE(m.contains("metrics_reason")) << m.dump(2);
  EXPECT_GE(m.at("max_error_m").get<double>(), m.at("ate_rmse_m").get<double>());
  EXPECT_EQ(r.report.at("truth_frame"), "map");
  // The trace: every estimate inside the truth's range, the searching ones unscored. The
  // component keeps no rows: they went to on_trace_row as they were matched.
  const auto& trace = *r.rows;
  ASSERT_EQ(trace.size(), 601U);
  EXPECT_FALSE(trace[19].scored);
  EXPECT_TRUE(trace[20].scored);
  ASSERT_TRUE(trace[100].nees);
  EXPECT_EQ(r.report.at("matched_samples"), 601);
  EXPECT_EQ(r.report.at("scored_samples"), 581);
  EXPECT_EQ(r.report.at("nees_skipped"), 0);
  const auto& c = static_cast<const LocalizationMetricsComponent&>(r.board->get("score"));
  EXPECT_EQ(c.truth_count(), 1501U);
  EXPECT_EQ(c.estimate_count(), 601U);
  EXPECT_EQ(c.retained_truth(), 1U);  // after stop(), only the last truth sample
  EXPECT_FALSE(r.report.contains("out_of_order_estimates"));
}

TEST(LocalizationMetricsComponent, TruthArrivingLateInBurstsGivesTheSameMetrics) {
  // Truth in bursts of 79 samples (3.16 s), after the estimates they belong to: 1501 truth
  // ticks = 19 bursts, so all of it arrives, the last burst at the final instant.
  const RunResult prompt = run();
  const RunResult late = run("", 60.0, 79);
  EXPECT_EQ(late.report.at("truth_samples"), 1501);
  EXPECT_EQ(prompt.report.at("metrics"), late.report.at("metrics"));
  // The same rows too.
  ASSERT_EQ(late.rows->size(), prompt.rows->size());
  for (std::size_t i = 0; i < late.rows->size(); ++i) {
    EXPECT_EQ((*late.rows)[i].t_s, (*prompt.rows)[i].t_s);
    EXPECT_EQ((*late.rows)[i].error_m, (*prompt.rows)[i].error_m);
  }
}

TEST(LocalizationMetricsComponent, PrefixAndMissingTruthGiveNullsAndAReason) {
  static const Registry r = registry();
  const std::string yaml =
      "seed: 21\nduration: 5\ncomponents:\n"
      "  - {name: vgps, type: test.noisy_estimate}\n"
      "  - {name: score, type: experiment.localization_metrics, params: {prefix: vgps_}}\n"
      "connections:\n  - vgps.fix -> score.estimate\n";
  Board board(parse_scenario(yaml, "t.yaml"), r);
  SchedulerOptions o;
  o.duration = seconds_to_ns(5.0);
  Scheduler(board, o).run();
  const auto report = board.get("score").report();
  const auto& m = report.at("metrics");
  EXPECT_TRUE(m.at("vgps_ate_rmse_m").is_null()) << m.dump(2);
  EXPECT_TRUE(m.at("vgps_nees_mean").is_null());
  EXPECT_NEAR(m.at("vgps_convergence_time_s").get<double>(), 2.0, 1e-9);
  EXPECT_NE(m.at("vgps_metrics_reason").get<std::string>().find("no truth samples"), std::string::npos);
  EXPECT_FALSE(m.contains("ate_rmse_m"));
  EXPECT_EQ(report.dump().find("NaN"), std::string::npos);
}

TEST(LocalizationMetricsComponent, SameSeedSameMetrics) {
  EXPECT_EQ(run().report, run().report);
  const auto five = run(", params: {rpe_delta_m: 5}").report.at("metrics");
  EXPECT_TRUE(five.contains("rpe_5m_rmse_m")) << five.dump(2);
  EXPECT_FALSE(five.contains("rpe_10m_rmse_m"));
}

}  // namespace
}  // namespace vtb::experiment
