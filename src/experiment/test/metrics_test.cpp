// The metric functions on synthetic trajectories with hand-computed answers.

#include "vtb/experiment/metrics.hpp"

#include "vtb/core/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <random>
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

// Fix times: converged 40 m off from t = 2 to 6 (a wrong place), lost at 6, converged 20 m off
// at 8 and 9, right (0.3 m) from 10 on; an estimate far off but searching never counts.
TEST(Metrics, TimeConvergedOnAWrongPoseAndTimeToACorrectFix) {
  const auto truth = straight_line(20.0, 0.1);
  std::vector<EstimatePose2> est;
  for (int i = 0; i <= 14; ++i) {
    const bool converged = (i >= 2 && i < 6) || i >= 8;
    const double dy = i < 6 ? 40.0 : i < 10 ? 20.0 : 0.3;
    est.push_back({.t_s = static_cast<double>(i), .x_m = static_cast<double>(i), .y_m = dy, .converged = converged});
  }
  const LocalizationMetrics m = compute_localization_metrics(truth, est);
  // Wrong: [2, 6) and [8, 10): 4 + 2 s; the longest stretch 4 s.
  EXPECT_DOUBLE_EQ(*m.wrong_converged_s, 6.0);
  EXPECT_DOUBLE_EQ(*m.longest_wrong_converged_s, 4.0);
  EXPECT_DOUBLE_EQ(*m.time_to_correct_fix_s, 10.0);
  EXPECT_DOUBLE_EQ(*m.convergence_time_s, 2.0) << "converging is not being right";

  MetricsOptions loose;
  loose.correct_fix_m = 25.0;
  loose.wrong_pose_m = 30.0;
  const LocalizationMetrics l = compute_localization_metrics(truth, est, loose);
  EXPECT_DOUBLE_EQ(*l.wrong_converged_s, 4.0);
  EXPECT_DOUBLE_EQ(*l.time_to_correct_fix_s, 8.0);

  // Never right: no time to a correct fix; searching only: nothing wrong either.
  est.resize(10);
  const LocalizationMetrics never = compute_localization_metrics(truth, est);
  EXPECT_FALSE(never.time_to_correct_fix_s);
  EXPECT_DOUBLE_EQ(*never.wrong_converged_s, 5.0);  // [2, 6) and [8, 9): the last holds no time
  for (auto& e : est) e.converged = false;
  const LocalizationMetrics unsure = compute_localization_metrics(truth, est);
  EXPECT_DOUBLE_EQ(*unsure.wrong_converged_s, 0.0);
  EXPECT_FALSE(unsure.time_to_correct_fix_s);

  MetricsOptions bad;
  bad.wrong_pose_m = 0.5;  // below correct_fix_m
  EXPECT_THROW(bad.validate(), InputError);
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

// --- The online accumulator against the batch algorithm of before it --------------------------

// compute_localization_metrics as it was before LocalizationAccumulator (sort, match against the
// whole truth, score), verbatim on the public helpers: the reference for "identical results".
std::optional<std::pair<std::size_t, double>> reference_locate(const std::vector<TruthPose2>& truth, double t_s,
                                                               std::size_t& b_out) {
  if (truth.empty() || !(t_s >= truth.front().t_s) || !(t_s <= truth.back().t_s)) return std::nullopt;
  const auto it = std::upper_bound(truth.begin(), truth.end(), t_s,
                                   [](double t, const TruthPose2& p) { return t < p.t_s; });
  if (it == truth.end()) {
    b_out = truth.size() - 1;
    return std::pair{truth.size() - 1, 0.0};
  }
  const auto b = static_cast<std::size_t>(it - truth.begin());
  const std::size_t a = b - 1;
  b_out = b;
  return std::pair{a, (t_s - truth[a].t_s) / (truth[b].t_s - truth[a].t_s)};
}

void reference_reason(std::string& reasons, const std::string& reason) {
  if (!reasons.empty()) reasons += "; ";
  reasons += reason;
}

LocalizationMetrics reference_metrics(std::vector<TruthPose2> truth, std::vector<EstimatePose2> estimates,
                                      const MetricsOptions& options) {
  std::stable_sort(truth.begin(), truth.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  std::stable_sort(estimates.begin(), estimates.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  LocalizationMetrics m;
  m.estimate_samples = estimates.size();
  m.truth_samples = truth.size();
  if (estimates.empty()) {
    m.reason = "no estimate samples";
    return m;
  }
  const double t_first = estimates.front().t_s;
  const double span_s = estimates.back().t_s - t_first;
  double converged_s = 0.0;
  std::size_t converged_count = 0;
  std::optional<double> t_converged;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    if (!estimates[i].converged) continue;
    ++converged_count;
    if (!t_converged) t_converged = estimates[i].t_s;
    if (i + 1 < estimates.size()) converged_s += estimates[i + 1].t_s - estimates[i].t_s;
  }
  const double tracking = span_s > 0.0 ? converged_s / span_s
                                       : static_cast<double>(converged_count) / static_cast<double>(estimates.size());
  m.mode_fraction_tracking = tracking;
  m.mode_fraction_search = 1.0 - tracking;
  m.converged_fraction = tracking;
  if (t_converged) m.convergence_time_s = *t_converged - t_first;
  if (truth.empty()) reference_reason(m.reason, "no truth samples");
  if (!t_converged) reference_reason(m.reason, "the estimate never converged (no tracking sample)");
  const std::vector<double> s_truth = path_length(truth);
  std::vector<TruthPose2> truth_at;
  std::vector<EstimatePose2> scored;
  std::vector<double> s_at;
  std::vector<double> errors, heading_errors, nees;
  for (const EstimatePose2& e : estimates) {
    std::size_t b = 0;
    const auto at = reference_locate(truth, e.t_s, b);
    if (!at) continue;
    const TruthPose2 t = *interpolate(truth, e.t_s);
    TraceRow row;
    row.t_s = e.t_s;
    row.truth_x_m = t.x_m, row.truth_y_m = t.y_m, row.truth_heading_rad = t.heading_rad;
    row.estimate_x_m = e.x_m, row.estimate_y_m = e.y_m;
    row.has_heading = e.has_heading;
    row.estimate_heading_rad = e.heading_rad;
    row.error_m = std::hypot(e.x_m - t.x_m, e.y_m - t.y_m);
    row.heading_error_rad = e.has_heading ? wrap_angle(e.heading_rad - t.heading_rad) : 0.0;
    row.converged = e.converged;
    row.scored = t_converged && e.t_s >= *t_converged;
    row.nees = nees_2d(e.x_m - t.x_m, e.y_m - t.y_m, e.cov_xx, e.cov_xy, e.cov_yy);
    ++m.matched_samples;
    if (row.scored) {
      ++m.scored_samples;
      truth_at.push_back(t);
      scored.push_back(e);
      s_at.push_back(s_truth[at->first] + at->second * (s_truth[b] - s_truth[at->first]));
      errors.push_back(row.error_m);
      if (e.has_heading) heading_errors.push_back(row.heading_error_rad);
      if (row.nees) {
        nees.push_back(*row.nees);
      } else {
        ++m.nees_skipped;
      }
    }
    m.trace.push_back(row);
  }
  // Fix times, from the whole trace.
  if (!m.trace.empty()) {
    double wrong = 0.0, longest = 0.0, stretch = 0.0;
    for (std::size_t i = 0; i < m.trace.size(); ++i) {
      const TraceRow& r = m.trace[i];
      if (!m.time_to_correct_fix_s && r.converged && r.error_m <= options.correct_fix_m) {
        m.time_to_correct_fix_s = r.t_s - t_first;
      }
      if (!(r.converged && r.error_m > options.wrong_pose_m)) {
        stretch = 0.0;
        continue;
      }
      if (i + 1 == m.trace.size()) continue;  // the last holds no time
      const double held = m.trace[i + 1].t_s - r.t_s;
      wrong += held;
      stretch += held;
      longest = std::max(longest, stretch);
    }
    m.wrong_converged_s = wrong;
    m.longest_wrong_converged_s = longest;
  }
  if (!truth.empty() && m.matched_samples == 0) {
    reference_reason(m.reason, "no estimate lies within the truth's time range");
  } else if (!truth.empty() && t_converged && m.scored_samples == 0) {
    reference_reason(m.reason, "no converged estimate lies within the truth's time range");
  }
  if (errors.empty()) return m;
  m.ate_rmse_m = rms(errors);
  m.median_error_m = median(errors);
  m.max_error_m = *std::max_element(errors.begin(), errors.end());
  m.final_error_m = errors.back();
  m.heading_rmse_rad = rms(heading_errors);
  if (!m.heading_rmse_rad) reference_reason(m.reason, "no estimate carries a heading (heading_rmse_rad)");
  const std::vector<double> rpe = relative_pose_errors(truth_at, scored, s_at, options.rpe_delta_m, options.rpe_tolerance);
  m.rpe_pairs = rpe.size();
  m.rpe_rmse_m = rms(rpe);
  if (!m.rpe_rmse_m) {
    reference_reason(m.reason,
                     fmt::format("no pair of converged estimates {:g} m of travel apart (rpe)", options.rpe_delta_m));
  }
  if (!nees.empty()) {
    double sum = 0.0;
    for (const double v : nees) sum += v;
    m.nees_mean = sum / static_cast<double>(nees.size());
  } else {
    reference_reason(m.reason, "no estimate reported a positive-definite position covariance (nees)");
  }
  return m;
}

// Every field, exactly (==, not near); the rows too when `rows` is given.
void expect_identical(const LocalizationMetrics& a, const LocalizationMetrics& b, const std::vector<TraceRow>* rows,
                      const std::string& where) {
  SCOPED_TRACE(where);
  EXPECT_EQ(a.estimate_samples, b.estimate_samples);
  EXPECT_EQ(a.truth_samples, b.truth_samples);
  EXPECT_EQ(a.matched_samples, b.matched_samples);
  EXPECT_EQ(a.scored_samples, b.scored_samples);
  EXPECT_EQ(a.nees_skipped, b.nees_skipped);
  EXPECT_EQ(a.rpe_pairs, b.rpe_pairs);
  EXPECT_EQ(a.ate_rmse_m, b.ate_rmse_m);
  EXPECT_EQ(a.median_error_m, b.median_error_m);
  EXPECT_EQ(a.max_error_m, b.max_error_m);
  EXPECT_EQ(a.final_error_m, b.final_error_m);
  EXPECT_EQ(a.heading_rmse_rad, b.heading_rmse_rad);
  EXPECT_EQ(a.convergence_time_s, b.convergence_time_s);
  EXPECT_EQ(a.converged_fraction, b.converged_fraction);
  EXPECT_EQ(a.mode_fraction_tracking, b.mode_fraction_tracking);
  EXPECT_EQ(a.mode_fraction_search, b.mode_fraction_search);
  EXPECT_EQ(a.rpe_rmse_m, b.rpe_rmse_m);
  EXPECT_EQ(a.nees_mean, b.nees_mean);
  EXPECT_EQ(a.time_to_correct_fix_s, b.time_to_correct_fix_s);
  EXPECT_EQ(a.wrong_converged_s, b.wrong_converged_s);
  EXPECT_EQ(a.longest_wrong_converged_s, b.longest_wrong_converged_s);
  EXPECT_EQ(a.reason, b.reason);
  if (!rows) return;
  ASSERT_EQ(rows->size(), a.trace.size());
  for (std::size_t i = 0; i < rows->size(); ++i) {
    const TraceRow& x = (*rows)[i];
    const TraceRow& y = a.trace[i];
    SCOPED_TRACE(i);
    EXPECT_EQ(x.t_s, y.t_s);
    EXPECT_EQ(x.truth_x_m, y.truth_x_m);
    EXPECT_EQ(x.truth_y_m, y.truth_y_m);
    EXPECT_EQ(x.truth_heading_rad, y.truth_heading_rad);
    EXPECT_EQ(x.estimate_x_m, y.estimate_x_m);
    EXPECT_EQ(x.estimate_y_m, y.estimate_y_m);
    EXPECT_EQ(x.has_heading, y.has_heading);
    EXPECT_EQ(x.estimate_heading_rad, y.estimate_heading_rad);
    EXPECT_EQ(x.error_m, y.error_m);
    EXPECT_EQ(x.heading_error_rad, y.heading_error_rad);
    EXPECT_EQ(x.converged, y.converged);
    EXPECT_EQ(x.scored, y.scored);
    EXPECT_EQ(x.nees, y.nees);
  }
}

struct RandomRun {
  std::vector<TruthPose2> truth;
  std::vector<EstimatePose2> estimates;
  MetricsOptions options;
};

// Irregular rates, ties in both streams (also an unconverged estimate at the time of the first
// converged one), estimates at truth times (the last one included), before and after the truth.
RandomRun random_run(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  RandomRun r;
  const auto n_truth = static_cast<std::size_t>(uniform(0.0, 1500.0));
  double t = uniform(0.0, 5.0), x = 0.0, y = 0.0, heading = uniform(-kPi, kPi);
  for (std::size_t i = 0; i < n_truth; ++i) {
    if (i > 0 && u01(rng) >= 0.05) t += uniform(0.01, 0.2);  // else a tie
    const double v = uniform(0.0, 2.0) * (u01(rng) < 0.1 ? 0.0 : 1.0);  // stops too
    heading = wrap_angle(heading + uniform(-0.3, 0.3));
    x += 0.1 * v * std::cos(heading);
    y += 0.1 * v * std::sin(heading);
    r.truth.push_back({t, x, y, heading});
  }
  const double t_end = r.truth.empty() ? 20.0 : r.truth.back().t_s;
  const double t_converge = uniform(-2.0, t_end);
  double te = uniform(-3.0, 3.0);
  bool converged_yet = false;
  while (te < t_end + uniform(-1.0, 3.0)) {
    EstimatePose2 e;
    if (!r.truth.empty() && u01(rng) < 0.15) {  // exactly at a truth time (the first at or after te)
      const auto it = std::lower_bound(r.truth.begin(), r.truth.end(), te,
                                       [](const TruthPose2& p, double tt) { return p.t_s < tt; });
      if (it != r.truth.end()) te = it->t_s;
    }
    e.t_s = te;
    e.x_m = x + uniform(-50.0, 50.0) * 0.01 + te * 0.3;
    e.y_m = uniform(-1.0, 1.0) - te * 0.2;
    e.has_heading = u01(rng) < 0.8;
    e.heading_rad = e.has_heading ? uniform(-kPi, kPi) : 0.0;
    if (u01(rng) < 0.8) {
      e.cov_xx = uniform(0.01, 1.0);
      e.cov_yy = uniform(0.01, 1.0);
      e.cov_xy = uniform(-0.5, 0.5) * std::sqrt(e.cov_xx * e.cov_yy) * (u01(rng) < 0.1 ? 3.0 : 1.0);
    }
    if (!converged_yet && te >= t_converge) {
      r.estimates.push_back(e);  // unconverged, then converged at the same time
      converged_yet = true;
    }
    e.converged = converged_yet && u01(rng) < 0.9;
    r.estimates.push_back(e);
    if (u01(rng) >= 0.05) te += uniform(0.02, 0.4);  // else a tie
  }
  if (!r.truth.empty() && u01(rng) < 0.5) r.estimates.push_back({.t_s = t_end, .x_m = 1.0, .converged = true});
  std::stable_sort(r.estimates.begin(), r.estimates.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  r.options.rpe_delta_m = uniform(0.3, 5.0);
  r.options.rpe_tolerance = uniform(0.0, 0.5);
  r.options.correct_fix_m = uniform(0.05, 2.0);
  r.options.wrong_pose_m = r.options.correct_fix_m + uniform(0.0, 3.0);
  return r;
}

TEST(LocalizationAccumulator, RandomStreamsGiveExactlyTheBatchMetrics) {
  std::mt19937_64 rng(20);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int run = 0; run < 60; ++run) {
    const RandomRun r = random_run(rng);
    const std::string where = fmt::format("run {}: {} truth, {} estimates", run, r.truth.size(), r.estimates.size());
    const LocalizationMetrics batch = compute_localization_metrics(r.truth, r.estimates, r.options);
    const LocalizationMetrics reference = reference_metrics(r.truth, r.estimates, r.options);
    expect_identical(batch, reference, &reference.trace, where + ", batch");

    // Online: each stream in order, the two interleaved in bursts of 1..60 samples (the truth or
    // the estimates arriving late), result() checked against the batch of what came so far.
    LocalizationAccumulator acc(r.options);
    std::vector<TraceRow> rows;
    acc.set_row_sink([&rows](const TraceRow& row) { rows.push_back(row); });
    std::size_t nt = 0, ne = 0;
    while (nt < r.truth.size() || ne < r.estimates.size()) {
      const bool truth_now = ne == r.estimates.size() || (nt < r.truth.size() && u01(rng) < 0.5);
      const auto burst = static_cast<std::size_t>(1.0 + 60.0 * u01(rng) * u01(rng));
      for (std::size_t k = 0; k < burst; ++k) {
        if (truth_now && nt < r.truth.size()) {
          ASSERT_TRUE(acc.add_truth(r.truth[nt++]));
        }
        if (!truth_now && ne < r.estimates.size()) {
          ASSERT_TRUE(acc.add_estimate(r.estimates[ne++]));
        }
      }
      if (u01(rng) < 0.05) {
        const std::vector<TruthPose2> truth_so_far(r.truth.begin(), r.truth.begin() + static_cast<std::ptrdiff_t>(nt));
        const std::vector<EstimatePose2> est_so_far(r.estimates.begin(),
                                                    r.estimates.begin() + static_cast<std::ptrdiff_t>(ne));
        expect_identical(acc.result(), reference_metrics(truth_so_far, est_so_far, r.options), nullptr,
                         where + fmt::format(", result() after {} truth, {} estimates", nt, ne));
      }
    }
    const LocalizationMetrics online = acc.finish();
    expect_identical(batch, online, &rows, where + ", online");
    EXPECT_TRUE(online.trace.empty());
    if (::testing::Test::HasFailure()) break;
  }
}

TEST(LocalizationAccumulator, RefusesSamplesOutOfTimeOrder) {
  LocalizationAccumulator acc;
  EXPECT_TRUE(acc.add_truth({1.0, 0.0, 0.0, 0.0}));
  EXPECT_TRUE(acc.add_truth({1.0, 1.0, 0.0, 0.0}));  // a tie is in order
  EXPECT_FALSE(acc.add_truth({0.5, 0.0, 0.0, 0.0}));
  EXPECT_TRUE(acc.add_truth({2.0, 2.0, 0.0, 0.0}));
  EXPECT_TRUE(acc.add_estimate({.t_s = 1.5, .x_m = 1.5, .converged = true}));
  EXPECT_FALSE(acc.add_estimate({.t_s = 1.2, .converged = true}));
  EXPECT_FALSE(acc.add_estimate({.t_s = std::nan(""), .converged = true}));
  const auto m = acc.finish();
  EXPECT_EQ(m.truth_samples, 3U);
  EXPECT_EQ(m.estimate_samples, 1U);
  EXPECT_DOUBLE_EQ(*m.ate_rmse_m, 0.0);
  EXPECT_FALSE(acc.add_truth({3.0, 0.0, 0.0, 0.0}));  // after finish()
}

TEST(LocalizationAccumulator, RetainsABoundedWindowOverAMillionTruthSamples) {
  // 10^4 s of truth at 100 Hz on a 200 m circle at 1 m/s, arriving late in bursts of up to 50;
  // estimates at irregular ~7 Hz, converged after 5 s.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  LocalizationAccumulator acc(MetricsOptions{10.0, 0.1});
  std::vector<TruthPose2> held;
  std::size_t burst = 1, max_truth = 0, max_pending = 0, max_rpe = 0;
  double te = 0.0;
  constexpr std::size_t kTruth = 1000000;
  for (std::size_t i = 0; i < kTruth; ++i) {
    const double t = 0.01 * static_cast<double>(i);
    const double th = t / 200.0;
    held.push_back({t, 200.0 * std::sin(th), 200.0 * (1.0 - std::cos(th)), wrap_angle(th)});
    while (te <= t) {
      const double th_e = te / 200.0;
      acc.add_estimate({.t_s = te, .x_m = 200.0 * std::sin(th_e) + 0.3 * (u01(rng) - 0.5),
                        .y_m = 200.0 * (1.0 - std::cos(th_e)), .has_heading = true, .heading_rad = wrap_angle(th_e),
                        .cov_xx = 0.01, .cov_yy = 0.01, .converged = te >= 5.0});
      te += 0.1 + 0.1 * u01(rng);
    }
    if (held.size() >= burst || i + 1 == kTruth) {
      for (const auto& p : held) acc.add_truth(p);
      held.clear();
      burst = 1 + static_cast<std::size_t>(50.0 * u01(rng));
    }
    max_truth = std::max(max_truth, acc.retained_truth());
    max_pending = std::max(max_pending, acc.pending_estimates());
    max_rpe = std::max(max_rpe, acc.retained_rpe());
  }
  EXPECT_EQ(acc.truth_samples(), kTruth);
  // A burst of truth is at most 50 samples = 0.5 s = 4 estimates; the window spans at most the
  // pending estimates plus the burst; RPE keeps ~11 m of 0.15 m steps.
  EXPECT_LE(max_truth, 64U);
  EXPECT_LE(max_pending, 8U);
  EXPECT_LE(max_rpe, 100U);
  const LocalizationMetrics m = acc.finish();
  EXPECT_EQ(m.matched_samples, m.estimate_samples);
  EXPECT_EQ(acc.retained_errors(), m.scored_samples);
  EXPECT_LT(*m.ate_rmse_m, 0.2);
  EXPECT_GT(m.rpe_pairs, 60000U);
}

}  // namespace
}  // namespace vtb::experiment
