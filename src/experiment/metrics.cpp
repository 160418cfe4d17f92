#include "vtb/experiment/metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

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

void add_reason(std::string& reasons, const std::string& reason) {
  if (!reasons.empty()) reasons += "; ";
  reasons += reason;
}

}  // namespace

std::optional<TruthPose2> interpolate(std::span<const TruthPose2> truth, double t_s) {
  const auto at = locate(truth, t_s);
  if (!at) return std::nullopt;
  const TruthPose2& p = truth[at->a];
  const TruthPose2& q = truth[at->b];
  const double u = at->alpha;
  return TruthPose2{t_s, p.x_m + u * (q.x_m - p.x_m), p.y_m + u * (q.y_m - p.y_m),
                    wrap_angle(p.heading_rad + u * wrap_angle(q.heading_rad - p.heading_rad))};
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
    const TruthPose2& ti = truth_at[i];
    const TruthPose2& tj = truth_at[j];
    const EstimatePose2& ei = estimate[i];
    const EstimatePose2& ej = estimate[j];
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
    errors.push_back(std::hypot(edx - tdx, edy - tdy));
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
}

LocalizationMetrics compute_localization_metrics(std::vector<TruthPose2> truth, std::vector<EstimatePose2> estimates,
                                                 const MetricsOptions& options) {
  options.validate();
  std::stable_sort(truth.begin(), truth.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  std::stable_sort(estimates.begin(), estimates.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  LocalizationMetrics m;
  m.estimate_samples = estimates.size();
  m.truth_samples = truth.size();
  if (estimates.empty()) {
    m.reason = "no estimate samples";
    return m;
  }

  // Modes and convergence need the estimates only.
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

  if (truth.empty()) add_reason(m.reason, "no truth samples");
  if (!t_converged) add_reason(m.reason, "the estimate never converged (no tracking sample)");

  // Match the estimates to the interpolated truth.
  const std::vector<double> s_truth = path_length(truth);
  std::vector<TruthPose2> truth_at;
  std::vector<EstimatePose2> scored;
  std::vector<double> s_at;
  std::vector<double> errors, heading_errors, nees;
  for (const EstimatePose2& e : estimates) {
    const auto at = locate(truth, e.t_s);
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
      s_at.push_back(s_truth[at->a] + at->alpha * (s_truth[at->b] - s_truth[at->a]));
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
  if (!truth.empty() && m.matched_samples == 0) {
    add_reason(m.reason, "no estimate lies within the truth's time range");
  } else if (!truth.empty() && t_converged && m.scored_samples == 0) {
    add_reason(m.reason, "no converged estimate lies within the truth's time range");
  }
  if (errors.empty()) return m;

  m.ate_rmse_m = rms(errors);
  m.median_error_m = median(errors);
  m.max_error_m = *std::max_element(errors.begin(), errors.end());
  m.final_error_m = errors.back();
  m.heading_rmse_rad = rms(heading_errors);
  if (!m.heading_rmse_rad) add_reason(m.reason, "no estimate carries a heading (heading_rmse_rad)");
  const std::vector<double> rpe = relative_pose_errors(truth_at, scored, s_at, options.rpe_delta_m, options.rpe_tolerance);
  m.rpe_pairs = rpe.size();
  m.rpe_rmse_m = rms(rpe);
  if (!m.rpe_rmse_m) {
    add_reason(m.reason, fmt::format("no pair of converged estimates {:g} m of travel apart (rpe)", options.rpe_delta_m));
  }
  if (!nees.empty()) {
    double sum = 0.0;
    for (const double v : nees) sum += v;
    m.nees_mean = sum / static_cast<double>(nees.size());
  } else {
    add_reason(m.reason, "no estimate reported a positive-definite position covariance (nees)");
  }
  return m;
}

}  // namespace vtb::experiment
