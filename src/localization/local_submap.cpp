#include "vtb/localization/local_submap.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "option_checks.hpp"

namespace vtb::localization {

void SubmapOptions::validate() const {
  detail::require_nonnegative("submap.length_m", length_m);
  detail::require_positive("submap.merge_radius_m", merge_radius_m);
  detail::require_nonnegative("submap.drift_per_m", drift_per_m);
  detail::require_count("submap.max_landmarks", max_landmarks);
  detail::require_count("submap.min_sightings", min_sightings);
}

LocalSubmap::LocalSubmap(SubmapOptions options) : options_(options) { options_.validate(); }

void LocalSubmap::move(const Pose2& d) {
  if (!enabled() || !std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.theta)) return;
  robot_ = robot_ * d;
  robot_.theta = wrap_angle(robot_.theta);
  driven_m_ += std::hypot(d.x, d.y);
  forget();
}

void LocalSubmap::add(std::span<const LocalLandmark> local_map) {
  if (!enabled()) return;
  ++local_maps_;
  const double c = std::cos(robot_.theta), s = std::sin(robot_.theta);
  const double r2 = options_.merge_radius_m * options_.merge_radius_m;
  const std::size_t existing = entries_.size();  // sightings of one local map do not merge with each other
  for (const LocalLandmark& o : local_map) {
    if (!std::isfinite(o.x) || !std::isfinite(o.y)) continue;
    LocalLandmark w = o;  // into the odometry frame: p = t + R p_robot, C = R C_robot R^T
    w.x = robot_.x + c * o.x - s * o.y;
    w.y = robot_.y + s * o.x + c * o.y;
    w.cov_xx = c * c * o.cov_xx - 2.0 * c * s * o.cov_xy + s * s * o.cov_yy;
    w.cov_yy = s * s * o.cov_xx + 2.0 * c * s * o.cov_xy + c * c * o.cov_yy;
    w.cov_xy = c * s * (o.cov_xx - o.cov_yy) + (c * c - s * s) * o.cov_xy;
    std::size_t best = existing;
    double best_d2 = r2;
    for (std::size_t k = 0; k < existing; ++k) {
      const LocalLandmark& e = entries_[k].landmark;
      if (e.class_id != w.class_id) continue;
      const double d2 = (e.x - w.x) * (e.x - w.x) + (e.y - w.y) * (e.y - w.y);
      if (d2 <= best_d2) {
        best_d2 = d2;
        best = k;
      }
    }
    if (best == existing) {
      entries_.push_back(Entry{});
      best = entries_.size() - 1;
    }
    Entry& e = entries_[best];
    ++e.sightings;
    e.sum_x += w.x;
    e.sum_y += w.y;
    if (w.diameter > 0.0) {
      e.sum_diameter += w.diameter;
      ++e.sized;
    }
    if (w.height > 0.0) {
      e.sum_height += w.height;
      ++e.heighted;
    }
    e.landmark = w;
    const double n = static_cast<double>(e.sightings);
    e.landmark.x = e.sum_x / n;
    e.landmark.y = e.sum_y / n;
    e.landmark.diameter = e.sized > 0 ? e.sum_diameter / static_cast<double>(e.sized) : 0.0;
    e.landmark.height = e.heighted > 0 ? e.sum_height / static_cast<double>(e.heighted) : 0.0;
    e.last_seen_m = driven_m_;
    e.last_local_map = local_maps_;
  }
  forget();
}

void LocalSubmap::forget() {
  std::erase_if(entries_, [&](const Entry& e) { return driven_m_ - e.last_seen_m > options_.length_m; });
  if (entries_.size() > options_.max_landmarks) {  // the oldest seen go (among equals, the earlier added)
    std::vector<std::size_t> order(entries_.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return entries_[a].last_seen_m < entries_[b].last_seen_m; });
    std::vector<char> drop(entries_.size(), 0);
    for (std::size_t k = 0; k < entries_.size() - options_.max_landmarks; ++k) drop[order[k]] = 1;
    std::size_t kept = 0;
    for (std::size_t k = 0; k < entries_.size(); ++k)
      if (!drop[k]) entries_[kept++] = entries_[k];
    entries_.resize(kept);
  }
}

std::vector<LocalLandmark> LocalSubmap::landmarks() const {
  std::vector<LocalLandmark> out;
  out.reserve(entries_.size());
  const double c = std::cos(robot_.theta), s = std::sin(robot_.theta);
  std::vector<std::size_t> order(entries_.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  const auto spread = [&](std::size_t k) { return entries_[k].landmark.cov_xx + entries_[k].landmark.cov_yy; };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return entries_[a].sightings != entries_[b].sightings ? entries_[a].sightings > entries_[b].sightings
                                                          : spread(a) < spread(b);
  });
  for (const std::size_t k : order) {
    const Entry& e = entries_[k];
    if (e.sightings < options_.min_sightings && e.last_local_map != local_maps_) continue;
    LocalLandmark o = e.landmark;  // back into the robot frame: p_robot = R^T (p - t), C = R^T C R
    const double dx = e.landmark.x - robot_.x, dy = e.landmark.y - robot_.y;
    o.x = c * dx + s * dy;
    o.y = -s * dx + c * dy;
    const LocalLandmark& w = e.landmark;
    o.cov_xx = c * c * w.cov_xx + 2.0 * c * s * w.cov_xy + s * s * w.cov_yy;
    o.cov_yy = s * s * w.cov_xx - 2.0 * c * s * w.cov_xy + c * c * w.cov_yy;
    o.cov_xy = -c * s * (w.cov_xx - w.cov_yy) + (c * c - s * s) * w.cov_xy;
    const double drift = options_.drift_per_m * (driven_m_ - e.last_seen_m);
    o.cov_xx += drift * drift;
    o.cov_yy += drift * drift;
    out.push_back(o);
  }
  return out;
}

void LocalSubmap::clear() {
  entries_.clear();
  robot_ = Pose2{};
  driven_m_ = 0.0;
  local_maps_ = 0;
}

}  // namespace vtb::localization
