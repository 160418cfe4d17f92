#include "vtb/localization/init_policy.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include "vtb/core/error.hpp"

namespace vtb::localization {

namespace {

// A sigma from an explicit setting, else from a variance, else a fallback.
double sigma_from(double setting, double variance, double fallback) {
  if (setting > 0.0) return setting;
  return std::isfinite(variance) && variance > 0.0 ? std::sqrt(variance) : fallback;
}

AreaOfInterest bounding_box(const LandmarkMap& map, double margin) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Landmark& l : map.landmarks()) {
    x0 = std::min(x0, l.x);
    x1 = std::max(x1, l.x);
    y0 = std::min(y0, l.y);
    y1 = std::max(y1, l.y);
  }
  return AreaOfInterest{x0 - margin, x1 + margin, y0 - margin, y1 + margin};
}

}  // namespace

void InitOptions::validate() const {
  if (!area.empty() && (area.size() != 4 || !(area[0] < area[1]) || !(area[2] < area[3]))) {
    throw InputError("area must be [x_min, x_max, y_min, y_max] with min < max");
  }
  if (!(area_margin_m >= 0.0) || !std::isfinite(area_margin_m))
    throw InputError(fmt::format("area_margin_m = {} (must be >= 0 and finite)", area_margin_m));
  if (!(prior_sigma_xy_m >= 0.0) || !std::isfinite(prior_sigma_xy_m))
    throw InputError(fmt::format("prior_sigma_xy_m = {} (must be >= 0 and finite)", prior_sigma_xy_m));
  if (!(prior_sigma_heading_rad >= 0.0) || !std::isfinite(prior_sigma_heading_rad))
    throw InputError(fmt::format("prior_sigma_heading_rad = {} (must be >= 0 and finite)", prior_sigma_heading_rad));
  if (mode == InitMode::kPose) {
    const auto& p = initial_pose;
    if (p.size() != 3 || !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      throw InputError("init: pose needs initial_pose: [x_m, y_m, heading_rad]");
    }
  }
}

InitPolicy::InitPolicy(const InitOptions& options, const LandmarkMap& map) : options_(options) {
  options_.validate();
  if (!options_.area.empty()) {
    const auto& a = options_.area;
    area_ = AreaOfInterest{a[0], a[1], a[2], a[3]};
    return;
  }
  if (map.empty()) return;  // no area: uniform and compass wait (searching)
  area_ = bounding_box(map, options_.area_margin_m);
  if (!(area_->x_min < area_->x_max) || !(area_->y_min < area_->y_max)) {
    throw InputError("the map's bounding box is degenerate", std::nullopt, "set area_margin_m > 0 or give `area`");
  }
}

void InitPolicy::start(ParticleFilter& filter) {
  if (options_.mode == InitMode::kUniform) {
    if (!area_) return;
    filter.initialize_uniform(*area_);
    used_ = "uniform";
  } else if (options_.mode == InitMode::kPose) {
    const auto& p = options_.initial_pose;
    PosePrior prior;
    prior.pose = Pose2{p[0], p[1], p[2]};
    prior.sigma_xy_m = options_.prior_sigma_xy_m > 0.0 ? options_.prior_sigma_xy_m : 1.0;
    prior.sigma_heading_rad = options_.prior_sigma_heading_rad > 0.0 ? options_.prior_sigma_heading_rad : 0.1;
    filter.initialize_around(prior);
    used_ = "pose";
  }
}

bool InitPolicy::try_initialize(ParticleFilter& filter, const GpsFix* gps, const CompassHeading* compass) {
  if (initialized()) return true;
  if (options_.mode == InitMode::kCompass) return from_compass(filter, compass);
  if (options_.mode == InitMode::kGps) return from_gps(filter, gps, compass);
  return false;
}

bool InitPolicy::from_compass(ParticleFilter& filter, const CompassHeading* compass) {
  if (!area_ || compass == nullptr || !std::isfinite(compass->heading_rad)) return false;
  const double sigma = sigma_from(options_.prior_sigma_heading_rad, compass->variance_rad2, 0.1);
  AreaOfInterest area = *area_;
  const double half = std::min(3.0 * sigma, std::numbers::pi);
  area.heading_min_rad = compass->heading_rad - half;
  area.heading_max_rad = compass->heading_rad + half;
  filter.initialize_uniform(area);
  used_ = "uniform+compass";
  return true;
}

bool InitPolicy::from_gps(ParticleFilter& filter, const GpsFix* gps, const CompassHeading* compass) {
  if (gps == nullptr || gps->status == GpsFix::Status::kNoFix) return false;
  if (!std::isfinite(gps->position[0]) || !std::isfinite(gps->position[1])) return false;
  PosePrior prior;
  prior.pose = Pose2{gps->position[0], gps->position[1], 0.0};
  const double var_xy = 0.5 * (gps->covariance[0] + gps->covariance[4]);
  prior.sigma_xy_m = sigma_from(options_.prior_sigma_xy_m, var_xy, 1.0);
  prior.sigma_heading_rad = std::numeric_limits<double>::infinity();
  std::optional<std::pair<double, double>> heading;  // value, variance
  if (compass != nullptr && std::isfinite(compass->heading_rad)) {
    heading = {compass->heading_rad, compass->variance_rad2};
  } else if (gps->has_heading && std::isfinite(gps->heading_rad)) {
    heading = {gps->heading_rad, gps->heading_variance_rad2};
  }
  if (heading) {
    prior.pose.theta = heading->first;
    prior.sigma_heading_rad = sigma_from(options_.prior_sigma_heading_rad, heading->second, 0.1);
  }
  filter.initialize_around(prior);
  used_ = heading ? "gps+compass" : "gps";
  return true;
}

}  // namespace vtb::localization
