#include "vtb/experiment/odometry_drift.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "vtb/board/pose3d.hpp"
#include "vtb/core/error.hpp"

namespace vtb::experiment {

namespace {

double angle_deg(const Mat3& R) { return Eigen::AngleAxisd(R).angle() * 180.0 / std::numbers::pi; }

}  // namespace

OdometryDrift odometry_drift(const std::vector<Isometry3>& estimate, const std::vector<Isometry3>& truth,
                             const std::vector<double>& segment_lengths_m) {
  OdometryDrift d;
  const std::size_t n = std::min(estimate.size(), truth.size());
  std::vector<double> along(n, 0.0);
  double rpe_t = 0.0, rpe_r = 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    along[i] = along[i - 1] + (truth[i].translation() - truth[i - 1].translation()).norm();
    const Isometry3 e = (truth[i - 1].inverse() * truth[i]).inverse() * (estimate[i - 1].inverse() * estimate[i]);
    rpe_t += e.translation().squaredNorm();
    rpe_r += std::pow(angle_deg(e.linear()), 2);
  }
  if (n > 1) {
    d.rpe_translation_rmse_m = std::sqrt(rpe_t / static_cast<double>(n - 1));
    d.rpe_rotation_rmse_deg = std::sqrt(rpe_r / static_cast<double>(n - 1));
    d.distance_m = along[n - 1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (const double length : segment_lengths_m) {
      const auto j = static_cast<std::size_t>(
          std::lower_bound(along.begin() + static_cast<std::ptrdiff_t>(i), along.end(), along[i] + length) - along.begin());
      if (j >= n) continue;
      const Isometry3 e = (truth[i].inverse() * truth[j]).inverse() * (estimate[i].inverse() * estimate[j]);
      // Over the distance actually driven between the two samples (at least the length; with
      // sparse samples the nominal length would overstate the drift by up to a step).
      const double driven = along[j] - along[i];
      d.translation_pct += 100.0 * e.translation().norm() / driven;
      d.rotation_deg_per_m += angle_deg(e.linear()) / driven;
      ++d.segments;
    }
  }
  if (d.segments > 0) {
    d.translation_pct /= static_cast<double>(d.segments);
    d.rotation_deg_per_m /= static_cast<double>(d.segments);
  }
  return d;
}

OdometryDriftComponent::OdometryDriftComponent(const ComponentContext& ctx) : Component(ctx) {}

void OdometryDriftComponent::configure() {
  const auto& lengths = lengths_.value();
  if (lengths.empty() || std::any_of(lengths.begin(), lengths.end(), [](double l) { return !(l > 0.0) || !std::isfinite(l); })) {
    throw InputError("segment_lengths_m must be a non-empty list of positive lengths", std::nullopt,
                     "e.g. segment_lengths_m: [10, 20, 50, 100]");
  }
}

void OdometryDriftComponent::react(TimeNs) {
  truth_.consume([&](const Sample<Pose3DWithCovariance>& s) { pending_truth_.emplace_back(s.stamp, to_isometry(s.value())); });
  estimate_.consume(
      [&](const Sample<Pose3DWithCovariance>& s) { pending_estimates_.emplace_back(s.stamp, to_isometry(s.value())); });
  // Pair each estimate once the truth has reached its stamp (the truth may come later).
  const TimeNs gap = seconds_to_ns(max_gap_.value());
  std::size_t used = 0;
  for (const auto& [stamp, pose] : pending_estimates_) {
    if (pending_truth_.empty() || pending_truth_.back().first < stamp) break;
    const auto after = std::upper_bound(pending_truth_.begin(), pending_truth_.end(), stamp,
                                        [](TimeNs t, const auto& e) { return t < e.first; });
    if (after == pending_truth_.begin() || stamp - std::prev(after)->first > gap) {
      ++unpaired_;
    } else {
      estimates_.push_back(pose);
      truths_.push_back(std::prev(after)->second);
    }
    ++used;
  }
  pending_estimates_.erase(pending_estimates_.begin(), pending_estimates_.begin() + static_cast<std::ptrdiff_t>(used));
  // Keep the truth that a waiting estimate may still need (and the newest).
  const TimeNs keep_from = pending_estimates_.empty() ? (pending_truth_.empty() ? 0 : pending_truth_.back().first)
                                                      : pending_estimates_.front().first - gap;
  const auto first_kept = std::lower_bound(pending_truth_.begin(), pending_truth_.end(), keep_from,
                                           [](const auto& e, TimeNs t) { return e.first < t; });
  if (first_kept != pending_truth_.begin()) pending_truth_.erase(pending_truth_.begin(), std::prev(first_kept));
}

nlohmann::json OdometryDriftComponent::report() const {
  const std::string p = prefix_.value();
  nlohmann::json m;
  const OdometryDrift d = odometry_drift(estimates_, truths_, lengths_.value());
  m[p + "frames"] = estimates_.size();
  m[p + "distance_m"] = d.distance_m;
  m[p + "segments"] = d.segments;
  if (estimates_.size() > 1) {
    m[p + "rpe_translation_rmse_m"] = d.rpe_translation_rmse_m;
    m[p + "rpe_rotation_rmse_deg"] = d.rpe_rotation_rmse_deg;
  } else {
    m[p + "rpe_translation_rmse_m"] = nullptr;
    m[p + "rpe_rotation_rmse_deg"] = nullptr;
  }
  if (d.segments > 0) {
    m[p + "translation_drift_pct"] = d.translation_pct;
    m[p + "rotation_drift_deg_per_m"] = d.rotation_deg_per_m;
  } else {
    m[p + "translation_drift_pct"] = nullptr;
    m[p + "rotation_drift_deg_per_m"] = nullptr;
    m[p + "metrics_reason"] = fmt::format("the run's {:.1f} m of paired path hold no segment of the shortest length",
                                          d.distance_m);
  }
  return {{"metrics", m}, {"unpaired_estimates", unpaired_}};
}

}  // namespace vtb::experiment
