// The metric functions on synthetic trajectories with hand-computed answers.

#include "vtb/experiment/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace vtb::experiment {
namespace {

constexpr double kPi = std::numbers::pi;

// Straight along +x at 1 m/s from t = 0 to t_end, sampled every dt (heading 0).
std::vector<TruthPose2> straight_line(double t_end, double dt) {
  std::vector<TruthPose2> truth;
  const auto n = static_cast<int>(std::lround(t_end / dt));
  for (int i = 0; i <= n; ++i) truth.push_back({i * dt, i * dt, 0.0, 0.0});
  return truth;
}

TEST(Metrics, WrapAngleIsHalfOpen) {
  EXPECT_DOUBLE_EQ(wrap_angle(1.5 * kPi), -0.5 * kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_NEAR(wrap_angle(7.0 * kPi + 0.25), -kPi + 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(wrap_angle(0.3), 0.3);
}

TEST(Metrics, InterpolationIsLinearAndTakesTheShortArcWithoutExtrapolating) {
  const std::vector<TruthPose2> truth{{0.0, 0.0, 0.0, 3.0}, {2.0, 2.0, 4.0, -3.0}};
  const auto mid = interpolate(truth, 1.0);
  ASSERT_TRUE(mid);
  EXPECT_DOUBLE_EQ(mid->x_m, 1.0);
  EXPECT_DOUBLE_EQ(mid->y_m, 2.0);
  // 3.0 -> -3.0 the short way crosses pi (0.283 rad), not zero (6 rad): halfway is pi.
  EXPECT_NEAR(std::abs(mid->heading_rad), kPi, 1e-12);
  const auto quarter = interpolate(truth, 0.5);
  EXPECT_NEAR(quarter->heading_rad, 3.0 + 0.25 * (2.0 * kPi - 6.0), 1e-12);
  // The ends are inside the range; beyond them there is no truth.
  EXPECT_DOUBLE_EQ(interpolate(truth, 0.0)->x_m, 0.0);
  EXPECT_DOUBLE_EQ(interpolate(truth, 2.0)->y_m, 4.0);
  EXPECT_FALSE(interpolate(truth, -1e-9));
  EXPECT_FALSE(interpolate(truth, 2.0 + 1e-9));
  EXPECT_FALSE(interpolate({}, 0.0));
  // One sample: only its own time.
  const std::vector<TruthPose2> one{{5.0, 1.0, 2.0, 0.5}};
  EXPECT_DOUBLE_EQ(interpolate(one, 5.0)->x_m, 1.0);
  EXPECT_FALSE(interpolate(one, 5.1));
  // Two samples at the same time (a jump): the later one holds from that time on.
  const std::vector<TruthPose2> jump{{0.0, 0.0, 0.0, 0.0}, {1.0, 1.0, 0.0, 0.0}, {1.0, 5.0, 0.0, 0.0}, {2.0, 6.0, 0.0, 0.0}};
  EXPECT_DOUBLE_EQ(interpolate(jump, 1.0)->x_m, 5.0);
  EXPECT_DOUBLE_EQ(interpolate(jump, 0.5)->x_m, 0.5);
  EXPECT_DOUBLE_EQ(interpolate(jump, 1.5)->x_m, 5.5);
}

TEST(Metrics, RmsMedianAndPathLength) {
  const std::vector<double> v{3.0, 4.0};
  EXPECT_DOUBLE_EQ(*rms(v), std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(*median(std::vector<double>{1.0, 5.0, 2.0, 8.0}), 3.5);
  EXPECT_DOUBLE_EQ(*median(std::vector<double>{3.0, 1.0, 2.0}), 2.0);
  EXPECT_FALSE(rms({}));
  EXPECT_FALSE(median({}));
  const std::vector<TruthPose2> l{{0, 0, 0, 0}, {1, 3, 4, 0}, {2, 3, 4, 0}, {3, 0, 0, 0}};
  EXPECT_EQ(path_length(l), (std::vector<double>{0.0, 5.0, 5.0, 10.0}));
}

TEST(Metrics, NeesWithAKnownCovariance) {
  EXPECT_DOUBLE_EQ(*nees_2d(1.0, 2.0, 1.0, 0.0, 4.0), 2.0);  // 1/1 + 4/4
  // P = [[2, 1], [1, 2]], P^-1 = [[2, -1], [-1, 2]] / 3: e = (1, 1) -> 2/3, e = (1, -1) -> 2.
  EXPECT_NEAR(*nees_2d(1.0, 1.0, 2.0, 1.0, 2.0), 2.0 / 3.0, 1e-15);
  EXPECT_NEAR(*nees_2d(1.0, -1.0, 2.0, 1.0, 2.0), 2.0, 1e-15);
  EXPECT_FALSE(nees_2d(1.0, 1.0, 0.0, 0.0, 0.0));   // not reported
  EXPECT_FALSE(nees_2d(1.0, 1.0, 1.0, 2.0, 1.0));   // not positive definite
  EXPECT_FALSE(nees_2d(1.0, 1.0, -1.0, 0.0, -1.0));
}

// Estimates at the truth times with the position mapped by f.
template <class F>
std::vector<EstimatePose2> estimates_of(const std::vector<TruthPose2>& truth, F f) {
  std::vector<EstimatePose2> e;
  for (const auto& t : truth) {
    EstimatePose2 s = f(t);
    s.t_s = t.t_s;
    s.converged = true;
    e.push_back(s);
  }
  return e;
}

TEST(Metrics, RpeOfAStraightLineWithAScaleError) {
  const auto truth = straight_line(40.0, 1.0);  // 41 samples, 1 m apart
  const std::vector<double> s = path_length(truth);
  // 5 % too long: every 10 m pair is 0.5 m off. Pairs (i, i + 10) for i = 0..30.
  const auto scaled = estimates_of(truth, [](const TruthPose2& t) {
    return EstimatePose2{.x_m = 1.05 * t.x_m, .y_m = 0.0, .has_heading = true};
  });
  const auto e = relative_pose_errors(truth, scaled, s, 10.0, 0.1);
  ASSERT_EQ(e.size(), 31U);
  for (const double v : e) EXPECT_NEAR(v, 0.5, 1e-12);
  // A constant offset has no relative error (but 3 m of ATE).
  const auto offset = estimates_of(truth, [](const TruthPose2& t) {
    return EstimatePose2{.x_m = t.x_m, .y_m = t.y_m + 3.0, .has_heading = true};
  });
  const auto m = compute_localization_metrics(truth, offset);
  EXPECT_NEAR(*m.rpe_rmse_m, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(*m.ate_rmse_m, 3.0);
  EXPECT_EQ(m.rpe_pairs, 31U);
  // The same path rotated by 90 degrees about the origin, with the heading rotated too: the
  // relative poses are the same, so RPE is 0; without the heading the world-frame displacements
  // (10 m along y vs along x) differ by 10 * sqrt(2).
  const auto rotated = estimates_of(truth, [](const TruthPose2& t) {
    return EstimatePose2{.x_m = -t.y_m, .y_m = t.x_m, .has_heading = true, .heading_rad = t.heading_rad + kPi / 2};
  });
  for (const double v : relative_pose_errors(truth, rotated, s, 10.0, 0.1)) EXPECT_NEAR(v, 0.0, 1e-12);
  auto rotated_no_heading = rotated;
  for (auto& r : rotated_no_heading) r.has_heading = false;
  for (const double v : relative_pose_errors(truth, rotated_no_heading, s, 10.0, 0.1)) {
    EXPECT_NEAR(v, 10.0 * std::sqrt(2.0), 1e-12);
  }
  // Estimates 3 s apart never land on 10 m +- 10 %: pairs of 12 m are skipped.
  std::vector<TruthPose2> sparse_truth;
  std::vector<EstimatePose2> sparse;
  std::vector<double> sparse_s;
  for (std::size_t i = 0; i < truth.size(); i += 4) {
    sparse_truth.push_back(truth[i]);
    sparse.push_back(scaled[i]);
    sparse_s.push_back(s[i]);
  }
  EXPECT_TRUE(relative_pose_errors(sparse_truth, sparse, sparse_s, 10.0, 0.1).empty());
  EXPECT_EQ(relative_pose_errors(sparse_truth, sparse, sparse_s, 10.0, 0.25).size(), 8U);  // 12 m pairs, i = 0..7
}

TEST(Metrics, AllMetricsOnAHandComputedRun) {
  const auto truth = straight_line(20.0, 0.1);
  // Estimates at t = 0..9 s: searching (100 m off, not scored) until t = 5, converged from then
  // on with y errors 0.1, -0.2, 0.3, 0.4, -0.5; lost again (kNoFix, still scored) at t = 7.
  const double dy[] = {100, 100, 100, 100, 100, 0.1, -0.2, 0.3, 0.4, -0.5};
  std::vector<EstimatePose2> est;
  for (int i = 0; i < 10; ++i) {
    EstimatePose2 e{.t_s = static_cast<double>(i), .x_m = static_cast<double>(i), .y_m = dy[i], .has_heading = true,
                    .heading_rad = 0.1, .cov_xx = 0.01, .cov_yy = 0.04, .converged = i >= 5 && i != 7};
    est.push_back(e);
  }
  // One estimate after the truth ends: not scored, but it is part of the run's time.
  est.push_back({.t_s = 25.0, .x_m = 0.0, .y_m = 0.0, .converged = true});
  const LocalizationMetrics m = compute_localization_metrics(truth, est);
  EXPECT_EQ(m.estimate_samples, 11U);
  EXPECT_EQ(m.matched_samples, 10U);
  EXPECT_EQ(m.scored_samples, 5U);
  ASSERT_EQ(m.trace.size(), 10U);
  EXPECT_FALSE(m.trace[4].scored);
  EXPECT_TRUE(m.trace[7].scored);
  EXPECT_NEAR(m.trace[6].error_m, 0.2, 1e-12);
  EXPECT_NEAR(*m.ate_rmse_m, std::sqrt(0.11), 1e-12);  // (0.01 + 0.04 + 0.09 + 0.16 + 0.25) / 5
  EXPECT_NEAR(*m.median_error_m, 0.3, 1e-12);
  EXPECT_NEAR(*m.max_error_m, 0.5, 1e-12);
  EXPECT_NEAR(*m.final_error_m, 0.5, 1e-12);
  EXPECT_NEAR(*m.heading_rmse_rad, 0.1, 1e-12);
  EXPECT_NEAR(*m.nees_mean, (0.25 + 1.0 + 2.25 + 4.0 + 6.25) / 5.0, 1e-12);  // dy^2 / 0.04
  EXPECT_DOUBLE_EQ(*m.convergence_time_s, 5.0);
  // Tracking: [5, 7) and [8, 9) and [9, 25) = 2 + 1 + 16 = 19 s of 25 s.
  EXPECT_NEAR(*m.converged_fraction, 19.0 / 25.0, 1e-12);
  EXPECT_NEAR(*m.mode_fraction_tracking + *m.mode_fraction_search, 1.0, 1e-12);
  // Less than 10 m of travel after convergence: no RPE, and the reason says so.
  EXPECT_FALSE(m.rpe_rmse_m);
  EXPECT_NE(m.reason.find("rpe"), std::string::npos) << m.reason;
}

TEST(Metrics, MissingDataGivesReasonsNotNumbers) {
  const auto truth = straight_line(10.0, 1.0);
  const auto none = compute_localization_metrics(truth, {});
  EXPECT_FALSE(none.ate_rmse_m);
  EXPECT_FALSE(none.convergence_time_s);
  EXPECT_EQ(none.reason, "no estimate samples");

  std::vector<EstimatePose2> searching{{.t_s = 1.0}, {.t_s = 2.0}};
  const auto never = compute_localization_metrics(truth, searching);
  EXPECT_FALSE(never.ate_rmse_m);
  EXPECT_FALSE(never.convergence_time_s);
  EXPECT_DOUBLE_EQ(*never.converged_fraction, 0.0);
  EXPECT_DOUBLE_EQ(*never.mode_fraction_search, 1.0);
  EXPECT_NE(never.reason.find("never converged"), std::string::npos) << never.reason;
  EXPECT_EQ(never.trace.size(), 2U);

  searching[1].converged = true;
  const auto no_truth = compute_localization_metrics({}, searching);
  EXPECT_FALSE(no_truth.ate_rmse_m);
  EXPECT_DOUBLE_EQ(*no_truth.convergence_time_s, 1.0);
  EXPECT_NE(no_truth.reason.find("no truth samples"), std::string::npos) << no_truth.reason;

  const std::vector<EstimatePose2> late{{.t_s = 50.0, .converged = true}};
  const auto outside = compute_localization_metrics(truth, late);
  EXPECT_FALSE(outside.ate_rmse_m);
  EXPECT_NE(outside.reason.find("time range"), std::string::npos) << outside.reason;
  // A lone estimate: fractions by count.
  EXPECT_DOUBLE_EQ(*outside.converged_fraction, 1.0);
}

TEST(Metrics, UnsortedInputIsSorted) {
  auto truth = straight_line(10.0, 1.0);
  std::reverse(truth.begin(), truth.end());
  const std::vector<EstimatePose2> est{{.t_s = 4.5, .x_m = 4.5, .y_m = 1.0, .converged = true},
                                       {.t_s = 2.5, .x_m = 2.5, .y_m = 2.0, .converged = true}};
  const auto m = compute_localization_metrics(truth, est);
  EXPECT_DOUBLE_EQ(*m.final_error_m, 1.0);  // the later one
  EXPECT_DOUBLE_EQ(*m.max_error_m, 2.0);
}

}  // namespace
}  // namespace vtb::experiment
