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

void LocalizationMetricsComponent::configure() {
  MetricsOptions{rpe_delta_.value(), rpe_tolerance_.value()}.validate();
}

void LocalizationMetricsComponent::drain() {
  estimate_.consume([&](const Sample<GpsFix>& s) {
    const GpsFix& f = s.value();
    if (!std::isfinite(f.position[0]) || !std::isfinite(f.position[1])) {
      ++rejected_estimates_;
      return;
    }
    if (estimate_frame_.empty()) estimate_frame_ = std::string(s.frame.name());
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
    estimates_.push_back(e);
  });
  truth_.consume([&](const Sample<Pose3DWithCovariance>& s) {
    const auto& p = s.value();
    const double yaw = yaw_of(p.orientation);
    if (!std::isfinite(p.position[0]) || !std::isfinite(p.position[1]) || !std::isfinite(yaw)) {
      ++rejected_truth_;
      return;
    }
    if (truth_frame_.empty()) truth_frame_ = std::string(s.frame.name());
    truth_samples_.push_back(TruthPose2{ns_to_seconds(s.stamp), p.position[0], p.position[1], yaw});
  });
  odometry_.consume([&](const Sample<Odometry>& s) { odometry_samples_.push_back(s); });
}

void LocalizationMetricsComponent::react(TimeNs /*now*/) {
  drain();
  const std::lock_guard lock(cache_mutex_);
  cache_.reset();
}

void LocalizationMetricsComponent::stop() {
  drain();
  const std::lock_guard lock(cache_mutex_);
  cache_ = compute_localization_metrics(truth_samples_, estimates_,
                                        MetricsOptions{rpe_delta_.value(), rpe_tolerance_.value()});
}

const LocalizationMetrics& LocalizationMetricsComponent::metrics() const {
  const std::lock_guard lock(cache_mutex_);
  if (!cache_) {
    cache_ = compute_localization_metrics(truth_samples_, estimates_,
                                          MetricsOptions{rpe_delta_.value(), rpe_tolerance_.value()});
  }
  return *cache_;
}

json LocalizationMetricsComponent::report() const {
  const LocalizationMetrics& m = metrics();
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
              {"odometry_samples", odometry_samples_.size()},
              {"estimate_frame", estimate_frame_},
              {"truth_frame", truth_frame_}};
  if (!m.reason.empty()) report["reason"] = m.reason;
  return report;
}

}  // namespace vtb::experiment
