#include "vtb/experiment/localization_metrics.hpp"

#include <fmt/format.h>

#include <cmath>

namespace vtb::experiment {

using nlohmann::json;

namespace {

// Yaw of a quaternion (w, x, y, z) about +z.
double yaw_of(const std::array<double, 4>& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

json number_or_null(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return *v;
}

}  // namespace

LocalizationMetricsComponent::LocalizationMetricsComponent(const ComponentContext& ctx) : Component(ctx) {}

MetricsOptions LocalizationMetricsComponent::options() const {
  return MetricsOptions{rpe_delta_.value(), rpe_tolerance_.value(), correct_fix_m_.value(), wrong_pose_m_.value()};
}

void LocalizationMetricsComponent::configure() {
  accumulator_.emplace(options());  // validates
  if (row_sink_) accumulator_->set_row_sink(row_sink_);
}

void LocalizationMetricsComponent::on_trace_row(LocalizationAccumulator::RowSink sink) {
  const std::lock_guard lock(mutex_);
  row_sink_ = std::move(sink);
  if (accumulator_) accumulator_->set_row_sink(row_sink_);
}

std::size_t LocalizationMetricsComponent::estimate_count() const {
  const std::lock_guard lock(mutex_);
  return accumulator_ ? accumulator_->estimate_samples() : 0;
}

std::size_t LocalizationMetricsComponent::truth_count() const {
  const std::lock_guard lock(mutex_);
  return accumulator_ ? accumulator_->truth_samples() : 0;
}

std::size_t LocalizationMetricsComponent::retained_truth() const {
  const std::lock_guard lock(mutex_);
  return accumulator_ ? accumulator_->retained_truth() : 0;
}

void LocalizationMetricsComponent::drain() {
  const std::lock_guard lock(mutex_);
  if (!accumulator_) configure();
  LocalizationAccumulator& acc = *accumulator_;
  if (!inputs_checked_) {  // the board is wired by now: an unconnected input will bring nothing
    inputs_checked_ = true;
    if (!truth_.connected()) acc.end_truth();
    if (!estimate_.connected()) acc.end_estimates();
  }
  estimate_.consume([&](const Sample<GpsFix>& s) {
    const GpsFix& f = s.value();
    if (!std::isfinite(f.position[0]) || !std::isfinite(f.position[1])) {
      ++rejected_estimates_;
      return;
    }
    EstimatePose2 e;
    e.t_s = ns_to_seconds(s.stamp);
    e.x_m = f.position[0];
    e.y_m = f.position[1];
    e.has_heading = f.has_heading && std::isfinite(f.heading_rad);
    e.heading_rad = e.has_heading ? f.heading_rad : 0.0;
    e.cov_xx = f.covariance[0];
    e.cov_xy = f.covariance[1];
    e.cov_yy = f.covariance[4];
    e.converged = f.status != GpsFix::Status::kNoFix;
    if (!acc.add_estimate(e)) {
      ++rejected_estimates_;
      ++out_of_order_estimates_;
      return;
    }
    if (estimate_frame_.empty()) estimate_frame_ = std::string(s.frame.name());
  });
  truth_.consume([&](const Sample<Pose3DWithCovariance>& s) {
    const auto& p = s.value();
    const double yaw = yaw_of(p.orientation);
    if (!std::isfinite(p.position[0]) || !std::isfinite(p.position[1]) || !std::isfinite(yaw)) {
      ++rejected_truth_;
      return;
    }
    if (!acc.add_truth(TruthPose2{ns_to_seconds(s.stamp), p.position[0], p.position[1], yaw})) {
      ++rejected_truth_;
      ++out_of_order_truth_;
      return;
    }
    if (truth_frame_.empty()) truth_frame_ = std::string(s.frame.name());
  });
  odometry_.consume([&](const Sample<Odometry>&) { ++odometry_samples_; });
}

void LocalizationMetricsComponent::react(TimeNs /*now*/) { drain(); }

void LocalizationMetricsComponent::stop() {
  drain();
  const std::lock_guard lock(mutex_);
  final_ = accumulator_->finish();
}

LocalizationMetrics LocalizationMetricsComponent::metrics() const {
  const std::lock_guard lock(mutex_);
  if (final_) return *final_;
  if (!accumulator_) return LocalizationAccumulator(options()).result();
  return accumulator_->result();
}

json LocalizationMetricsComponent::report() const {
  const LocalizationMetrics m = metrics();
  const std::string& p = prefix_.value();
  json metrics = json::object();
  metrics[p + "ate_rmse_m"] = number_or_null(m.ate_rmse_m);
  metrics[p + "median_error_m"] = number_or_null(m.median_error_m);
  metrics[p + "max_error_m"] = number_or_null(m.max_error_m);
  metrics[p + "final_error_m"] = number_or_null(m.final_error_m);
  metrics[p + "heading_rmse_rad"] = number_or_null(m.heading_rmse_rad);
  metrics[p + "convergence_time_s"] = number_or_null(m.convergence_time_s);
  metrics[p + "converged_fraction"] = number_or_null(m.converged_fraction);
  metrics[p + fmt::format("rpe_{:g}m_rmse_m", rpe_delta_.value())] = number_or_null(m.rpe_rmse_m);
  metrics[p + "nees_mean"] = number_or_null(m.nees_mean);
  metrics[p + "mode_fraction_tracking"] = number_or_null(m.mode_fraction_tracking);
  metrics[p + "mode_fraction_search"] = number_or_null(m.mode_fraction_search);
  metrics[p + "time_to_correct_fix_s"] = number_or_null(m.time_to_correct_fix_s);
  metrics[p + "wrong_converged_s"] = number_or_null(m.wrong_converged_s);
  metrics[p + "longest_wrong_converged_s"] = number_or_null(m.longest_wrong_converged_s);
  metrics[p + "estimate_samples"] = m.estimate_samples;
  if (!m.reason.empty()) metrics[p + "metrics_reason"] = m.reason;
  json report{{"metrics", metrics},
              {"estimate_samples", m.estimate_samples},
              {"truth_samples", m.truth_samples},
              {"matched_samples", m.matched_samples},
              {"scored_samples", m.scored_samples},
              {"rpe_pairs", m.rpe_pairs},
              {"nees_skipped", m.nees_skipped},
              {"rejected_estimates", rejected_estimates_},
              {"rejected_truth", rejected_truth_},
              {"odometry_samples", odometry_samples_},
              {"estimate_frame", estimate_frame_},
              {"truth_frame", truth_frame_}};
  if (!m.reason.empty()) report["reason"] = m.reason;
  // Only when there are some (a report without them is the one of before the streaming).
  if (out_of_order_estimates_ > 0) report["out_of_order_estimates"] = out_of_order_estimates_;
  if (out_of_order_truth_ > 0) report["out_of_order_truth"] = out_of_order_truth_;
  return report;
}

}  // namespace vtb::experiment
