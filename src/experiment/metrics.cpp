#include "vtb/experiment/metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>

#include "vtb/core/error.hpp"

namespace vtb::experiment {

namespace {

// The truth segment [a, a + 1] holding t and the fraction along it; nullopt outside the range.
struct Located {
  std::size_t a = 0;
  std::size_t b = 0;
  double alpha = 0.0;
};

std::optional<Located> locate(std::span<const TruthPose2> truth, double t_s) {
  if (truth.empty() || !(t_s >= truth.front().t_s) || !(t_s <= truth.back().t_s)) return std::nullopt;
  const auto it = std::upper_bound(truth.begin(), truth.end(), t_s,
                                   [](double t, const TruthPose2& p) { return t < p.t_s; });
  if (it == truth.end()) return Located{truth.size() - 1, truth.size() - 1, 0.0};  // t == last time
  const auto b = static_cast<std::size_t>(it - truth.begin());
  const std::size_t a = b - 1;  // b > 0 because t >= the first time
  return Located{a, b, (t_s - truth[a].t_s) / (truth[b].t_s - truth[a].t_s)};
}

// The truth at t, the fraction u of the way from p to q (linear; heading along the short arc).
TruthPose2 between(const TruthPose2& p, const TruthPose2& q, double u, double t_s) {
  return TruthPose2{t_s, p.x_m + u * (q.x_m - p.x_m), p.y_m + u * (q.y_m - p.y_m),
                    wrap_angle(p.heading_rad + u * wrap_angle(q.heading_rad - p.heading_rad))};
}

// The error of the RPE pair (i, j) (see the header).
double pair_error(const TruthPose2& ti, const TruthPose2& tj, const EstimatePose2& ei, const EstimatePose2& ej) {
  double tdx = tj.x_m - ti.x_m, tdy = tj.y_m - ti.y_m;
  double edx = ej.x_m - ei.x_m, edy = ej.y_m - ei.y_m;
  if (ei.has_heading) {
    // Both displacements in their own frame at i.
    const double ct = std::cos(ti.heading_rad), st = std::sin(ti.heading_rad);
    const double ce = std::cos(ei.heading_rad), se = std::sin(ei.heading_rad);
    const double tx = ct * tdx + st * tdy, ty = -st * tdx + ct * tdy;
    const double ex = ce * edx + se * edy, ey = -se * edx + ce * edy;
    tdx = tx, tdy = ty, edx = ex, edy = ey;
  }
  return std::hypot(edx - tdx, edy - tdy);
}

void add_reason(std::string& reasons, const std::string& reason) {
  if (!reasons.empty()) reasons += "; ";
  reasons += reason;
}

}  // namespace

std::optional<TruthPose2> interpolate(std::span<const TruthPose2> truth, double t_s) {
  const auto at = locate(truth, t_s);
  if (!at) return std::nullopt;
  return between(truth[at->a], truth[at->b], at->alpha, t_s);
}

std::vector<double> path_length(std::span<const TruthPose2> truth) {
  std::vector<double> s(truth.size(), 0.0);
  for (std::size_t i = 1; i < truth.size(); ++i) {
    s[i] = s[i - 1] + std::hypot(truth[i].x_m - truth[i - 1].x_m, truth[i].y_m - truth[i - 1].y_m);
  }
  return s;
}

std::optional<double> rms(std::span<const double> values) {
  if (values.empty()) return std::nullopt;
  double sum = 0.0;
  for (const double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

std::optional<double> median(std::span<const double> values) {
  if (values.empty()) return std::nullopt;
  std::vector<double> v(values.begin(), values.end());
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

std::optional<double> nees_2d(double ex, double ey, double cov_xx, double cov_xy, double cov_yy) {
  const double det = cov_xx * cov_yy - cov_xy * cov_xy;
  if (!(cov_xx > 0.0) || !(det > 0.0) || !std::isfinite(det)) return std::nullopt;
  // [ex ey] P^-1 [ex ey]^T with P^-1 = [[yy, -xy], [-xy, xx]] / det.
  return (ex * ex * cov_yy - 2.0 * ex * ey * cov_xy + ey * ey * cov_xx) / det;
}

std::vector<double> relative_pose_errors(std::span<const TruthPose2> truth_at, std::span<const EstimatePose2> estimate,
                                         std::span<const double> s_m, double delta_m, double tolerance) {
  std::vector<double> errors;
  const std::size_t n = std::min({truth_at.size(), estimate.size(), s_m.size()});
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    j = std::max(j, i + 1);
    while (j < n && s_m[j] - s_m[i] < delta_m) ++j;
    if (j >= n) break;  // s is non-decreasing: no later i finds a pair either
    if (s_m[j] - s_m[i] > (1.0 + tolerance) * delta_m) continue;
    errors.push_back(pair_error(truth_at[i], truth_at[j], estimate[i], estimate[j]));
  }
  return errors;
}

void MetricsOptions::validate() const {
  if (!(rpe_delta_m > 0.0) || !std::isfinite(rpe_delta_m)) {
    throw InputError(fmt::format("rpe_delta_m must be a distance > 0 m, got {}", rpe_delta_m));
  }
  if (!(rpe_tolerance >= 0.0) || !std::isfinite(rpe_tolerance)) {
    throw InputError(fmt::format("rpe_tolerance must be >= 0, got {}", rpe_tolerance));
  }
  if (!(correct_fix_m > 0.0) || !std::isfinite(correct_fix_m)) {
    throw InputError(fmt::format("correct_fix_m must be a distance > 0 m, got {}", correct_fix_m));
  }
  if (!(wrong_pose_m >= correct_fix_m) || !std::isfinite(wrong_pose_m)) {
    throw InputError(fmt::format("wrong_pose_m must be a distance >= correct_fix_m ({} m), got {}", correct_fix_m,
                                 wrong_pose_m));
  }
}

LocalizationMetrics compute_localization_metrics(std::vector<TruthPose2> truth, std::vector<EstimatePose2> estimates,
                                                 const MetricsOptions& options) {
  options.validate();
  std::stable_sort(truth.begin(), truth.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  std::stable_sort(estimates.begin(), estimates.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  LocalizationAccumulator accumulator(options);
  std::vector<TraceRow> rows;
  accumulator.set_row_sink([&rows](const TraceRow& row) { rows.push_back(row); });
  for (const TruthPose2& p : truth) accumulator.add_truth(p);
  for (const EstimatePose2& e : estimates) accumulator.add_estimate(e);
  LocalizationMetrics m = accumulator.finish();
  m.trace = std::move(rows);
  return m;
}

// --- LocalizationAccumulator ---------------------------------------------------------------------

void LocalizationAccumulator::RunningMedian::add(double v) {
  // lower: a max-heap of the floor(n/2) smallest; upper: a min-heap of the rest.
  if (upper.empty() || !(v < upper.front())) {
    upper.push_back(v);
    std::push_heap(upper.begin(), upper.end(), std::greater<>{});
  } else {
    lower.push_back(v);
    std::push_heap(lower.begin(), lower.end());
  }
  if (upper.size() > lower.size() + 1) {
    std::pop_heap(upper.begin(), upper.end(), std::greater<>{});
    lower.push_back(upper.back());
    upper.pop_back();
    std::push_heap(lower.begin(), lower.end());
  } else if (lower.size() > upper.size()) {
    std::pop_heap(lower.begin(), lower.end());
    upper.push_back(lower.back());
    lower.pop_back();
    std::push_heap(upper.begin(), upper.end(), std::greater<>{});
  }
}

std::optional<double> LocalizationAccumulator::RunningMedian::value(std::span<const double> extra) const {
  if (!extra.empty()) {
    std::vector<double> all(lower);
    all.insert(all.end(), upper.begin(), upper.end());
    all.insert(all.end(), extra.begin(), extra.end());
    return median(all);
  }
  if (upper.empty()) return std::nullopt;
  // As median(): the value at n / 2 in order, averaged with the largest below it for an even n.
  if (upper.size() > lower.size()) return upper.front();
  return 0.5 * (lower.front() + upper.front());
}

LocalizationAccumulator::LocalizationAccumulator(const MetricsOptions& options) : options_(options) {
  options_.validate();
}

bool LocalizationAccumulator::add_truth(const TruthPose2& p) {
  State& s = state_;
  if (s.truth_ended || !std::isfinite(p.t_s) || (s.truth_samples > 0 && p.t_s < s.last_truth_t)) return false;
  double s_m = 0.0;
  if (s.truth_samples == 0) {
    s.first_truth_t = p.t_s;
  } else {
    const TruthAt& last = s.window.back();
    s_m = last.s_m + std::hypot(p.x_m - last.pose.x_m, p.y_m - last.pose.y_m);
  }
  s.window.push_back(TruthAt{p, s_m});
  s.last_truth_t = p.t_s;
  ++s.truth_samples;
  drain(s, options_, &median_, nullptr, sink_ ? &sink_ : nullptr);
  return true;
}

bool LocalizationAccumulator::add_estimate(const EstimatePose2& e) {
  State& s = state_;
  if (s.estimates_ended || !std::isfinite(e.t_s) || (s.estimate_samples > 0 && e.t_s < s.t_last)) return false;
  // Each estimate holds until the next one.
  if (s.estimate_samples == 0) {
    s.t_first = e.t_s;
  } else if (s.last_converged) {
    s.converged_s += e.t_s - s.t_last;
  }
  s.t_last = e.t_s;
  s.last_converged = e.converged;
  if (e.converged) {
    ++s.converged_count;
    if (!s.t_converged) s.t_converged = e.t_s;
  }
  ++s.estimate_samples;
  s.pending.push_back(e);
  drain(s, options_, &median_, nullptr, sink_ ? &sink_ : nullptr);
  return true;
}

void LocalizationAccumulator::end_truth() {
  state_.truth_ended = true;
  drain(state_, options_, &median_, nullptr, sink_ ? &sink_ : nullptr);
}

void LocalizationAccumulator::end_estimates() {
  state_.estimates_ended = true;
  drain(state_, options_, &median_, nullptr, sink_ ? &sink_ : nullptr);
}

LocalizationMetrics LocalizationAccumulator::finish() {
  state_.truth_ended = true;
  state_.estimates_ended = true;
  drain(state_, options_, &median_, nullptr, sink_ ? &sink_ : nullptr);
  return metrics_of(state_, options_, median_, {});
}

LocalizationMetrics LocalizationAccumulator::result() const {
  State s = state_;  // small: the window, the pending estimates and the RPE candidates
  s.truth_ended = true;
  s.estimates_ended = true;
  std::vector<double> extra;  // errors of the estimates matched only now (not in median_)
  drain(s, options_, nullptr, &extra, nullptr);
  return metrics_of(s, options_, median_, extra);
}

void LocalizationAccumulator::drain(State& s, const MetricsOptions& options, RunningMedian* store,
                                    std::vector<double>* extra, const RowSink* sink) {
  while (!s.pending.empty()) {
    const EstimatePose2 e = s.pending.front();
    // Where the estimate lies in the truth (locate()): b = the first truth sample after it,
    // a = the one before b; at the last truth time (once no more can come) a = b = the last.
    bool matched = false;
    TruthAt p, q;
    double alpha = 0.0;
    if (s.window.empty()) {
      if (!s.truth_ended) break;  // no truth yet
    } else if (e.t_s >= s.first_truth_t) {
      const auto b = std::upper_bound(s.window.begin(), s.window.end(), e.t_s,
                                      [](double t, const TruthAt& x) { return t < x.pose.t_s; });
      if (b == s.window.end()) {
        if (!s.truth_ended) break;  // a later truth sample may come
        if (e.t_s <= s.last_truth_t) {
          matched = true;
          p = q = s.window.back();
        }
      } else {
        if (b == s.window.begin()) throw std::logic_error("LocalizationAccumulator: the truth window lost a sample still needed");
        matched = true;
        p = *(b - 1);
        q = *b;
        alpha = (e.t_s - p.pose.t_s) / (q.pose.t_s - p.pose.t_s);
      }
    }
    // Scored from the first converged estimate on; before any converged, unknown while a later
    // estimate at the same time may still converge.
    bool scored = false;
    if (matched) {
      if (s.t_converged) {
        scored = e.t_s >= *s.t_converged;
      } else if (!s.estimates_ended && !(s.t_last > e.t_s)) {
        break;
      }
    }
    s.pending.pop_front();
    if (!matched) continue;

    const TruthPose2 t = between(p.pose, q.pose, alpha, e.t_s);
    TraceRow row;
    row.t_s = e.t_s;
    row.truth_x_m = t.x_m, row.truth_y_m = t.y_m, row.truth_heading_rad = t.heading_rad;
    row.estimate_x_m = e.x_m, row.estimate_y_m = e.y_m;
    row.has_heading = e.has_heading;
    row.estimate_heading_rad = e.heading_rad;
    row.error_m = std::hypot(e.x_m - t.x_m, e.y_m - t.y_m);
    row.heading_error_rad = e.has_heading ? wrap_angle(e.heading_rad - t.heading_rad) : 0.0;
    row.converged = e.converged;
    row.scored = scored;
    row.nees = nees_2d(e.x_m - t.x_m, e.y_m - t.y_m, e.cov_xx, e.cov_xy, e.cov_yy);
    // Fix times: the previous matched sample held until this one.
    if (s.matched > 0 && s.row_wrong) {
      const double held = e.t_s - s.row_t;
      s.wrong_s += held;
      s.wrong_run_s += held;
      s.longest_wrong_s = std::max(s.longest_wrong_s, s.wrong_run_s);
    }
    s.row_wrong = e.converged && row.error_m > options.wrong_pose_m;
    if (!s.row_wrong) s.wrong_run_s = 0.0;
    s.row_t = e.t_s;
    if (!s.t_correct && e.converged && row.error_m <= options.correct_fix_m) s.t_correct = e.t_s;
    ++s.matched;
    if (row.scored) {
      ++s.scored;
      const double err = row.error_m;
      s.error_sq_sum += err * err;
      if (s.scored == 1 || s.max_error < err) s.max_error = err;  // as std::max_element
      s.final_error = err;
      if (store) store->add(err);
      if (extra) extra->push_back(err);
      if (e.has_heading) {
        ++s.heading_count;
        s.heading_sq_sum += row.heading_error_rad * row.heading_error_rad;
      }
      if (row.nees) {
        ++s.nees_count;
        s.nees_sum += *row.nees;
      } else {
        ++s.nees_skipped;
      }
      s.rpe.push_back(Scored{t, e, p.s_m + alpha * (q.s_m - p.s_m)});
      advance_rpe(s, options);
    }
    if (sink && *sink) (*sink)(row);
  }
  trim_truth(s);
}

void LocalizationAccumulator::advance_rpe(State& s, const MetricsOptions& options) {
  // relative_pose_errors() with i = the front: j = the first later scored sample >= delta of
  // travel on; a front without one waits (s is non-decreasing, so it is the first such j).
  auto& d = s.rpe;
  const double delta_m = options.rpe_delta_m;
  while (d.size() >= 2) {
    std::size_t j = std::max<std::size_t>(s.rpe_j, 1);
    while (j < d.size() && d[j].s_m - d[0].s_m < delta_m) ++j;
    s.rpe_j = j;
    if (j >= d.size()) return;
    if (!(d[j].s_m - d[0].s_m > (1.0 + options.rpe_tolerance) * delta_m)) {
      const double err = pair_error(d[0].truth, d[j].truth, d[0].estimate, d[j].estimate);
      s.rpe_sq_sum += err * err;
      ++s.rpe_pairs;
    }
    d.pop_front();
    s.rpe_j = j - 1;
  }
}

void LocalizationAccumulator::trim_truth(State& s) {
  // Later estimates are no earlier than the oldest pending one, or than the last one; they need
  // the truth from the last sample at or before that time on. Before the first estimate, all.
  if (s.window.size() < 2) return;
  double keep_from = 0.0;
  if (!s.pending.empty()) {
    keep_from = s.pending.front().t_s;
  } else if (s.estimates_ended) {
    keep_from = s.last_truth_t;  // nothing needs the truth any more; keep the last for add_truth
  } else if (s.estimate_samples > 0) {
    keep_from = s.t_last;
  } else {
    return;
  }
  while (s.window.size() >= 2 && s.window[1].pose.t_s <= keep_from) s.window.pop_front();
}

LocalizationMetrics LocalizationAccumulator::metrics_of(const State& s, const MetricsOptions& options,
                                                        const RunningMedian& errors, std::span<const double> extra) {
  LocalizationMetrics m;
  m.estimate_samples = s.estimate_samples;
  m.truth_samples = s.truth_samples;
  if (s.estimate_samples == 0) {
    m.reason = "no estimate samples";
    return m;
  }

  // Modes and convergence need the estimates only.
  const double span_s = s.t_last - s.t_first;
  const double tracking = span_s > 0.0 ? s.converged_s / span_s
                                       : static_cast<double>(s.converged_count) / static_cast<double>(s.estimate_samples);
  m.mode_fraction_tracking = tracking;
  m.mode_fraction_search = 1.0 - tracking;
  m.converged_fraction = tracking;
  if (s.t_converged) m.convergence_time_s = *s.t_converged - s.t_first;

  if (s.truth_samples == 0) add_reason(m.reason, "no truth samples");
  if (!s.t_converged) add_reason(m.reason, "the estimate never converged (no tracking sample)");

  m.matched_samples = s.matched;
  m.scored_samples = s.scored;
  m.nees_skipped = s.nees_skipped;
  if (s.matched > 0) {
    m.wrong_converged_s = s.wrong_s;
    m.longest_wrong_converged_s = s.longest_wrong_s;
    if (s.t_correct) m.time_to_correct_fix_s = *s.t_correct - s.t_first;
  }
  if (s.truth_samples > 0 && m.matched_samples == 0) {
    add_reason(m.reason, "no estimate lies within the truth's time range");
  } else if (s.truth_samples > 0 && s.t_converged && m.scored_samples == 0) {
    add_reason(m.reason, "no converged estimate lies within the truth's time range");
  }
  if (s.scored == 0) return m;

  m.ate_rmse_m = std::sqrt(s.error_sq_sum / static_cast<double>(s.scored));
  m.median_error_m = errors.value(extra);
  m.max_error_m = s.max_error;
  m.final_error_m = s.final_error;
  if (s.heading_count > 0) m.heading_rmse_rad = std::sqrt(s.heading_sq_sum / static_cast<double>(s.heading_count));
  if (!m.heading_rmse_rad) add_reason(m.reason, "no estimate carries a heading (heading_rmse_rad)");
  m.rpe_pairs = s.rpe_pairs;
  if (s.rpe_pairs > 0) m.rpe_rmse_m = std::sqrt(s.rpe_sq_sum / static_cast<double>(s.rpe_pairs));
  if (!m.rpe_rmse_m) {
    add_reason(m.reason, fmt::format("no pair of converged estimates {:g} m of travel apart (rpe)", options.rpe_delta_m));
  }
  if (s.nees_count > 0) {
    m.nees_mean = s.nees_sum / static_cast<double>(s.nees_count);
  } else {
    add_reason(m.reason, "no estimate reported a positive-definite position covariance (nees)");
  }
  return m;
}

}  // namespace vtb::experiment
