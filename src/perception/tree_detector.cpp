#include "vtb/perception/tree_detector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "vtb/core/error.hpp"
#include "vtb/perception/circle_fit.hpp"

namespace vtb::perception {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

bool valid_range(float r) { return std::isfinite(r) && r >= 0.0F; }

Vec2 planar_point(const LaserScan& scan, std::size_t i) {
  const double r = scan.range_m[i];
  const double az = scan.azimuth_rad[i];
  const double ce = scan.elevation_rad.empty() ? 1.0 : std::cos(static_cast<double>(scan.elevation_rad[i]));
  return {r * ce * std::cos(az), r * ce * std::sin(az)};
}

// Angular extent of points seen from c (radians, < 2π for an arc).
double arc_extent(const std::vector<Vec2>& points, const Vec2& c) {
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  const double ref = std::atan2(mean.y() - c.y(), mean.x() - c.x());
  double lo = 0.0;
  double hi = 0.0;
  for (const Vec2& p : points) {
    double a = std::atan2(p.y() - c.y(), p.x() - c.x()) - ref;
    a = std::remainder(a, 2.0 * M_PI);
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  return hi - lo;
}

}  // namespace

void TreeDetectorOptions::validate() const {
  require(jump_m > 0.0 && std::isfinite(jump_m), fmt::format("jump_m must be > 0 (got {})", jump_m));
  require(jump_per_m >= 0.0 && std::isfinite(jump_per_m), fmt::format("jump_per_m must be >= 0 (got {})", jump_per_m));
  require(max_gap_beams >= 0, fmt::format("max_gap_beams must be >= 0 (got {})", max_gap_beams));
  require(min_points >= 3, fmt::format("min_points must be >= 3: a circle needs three points (got {})", min_points));
  require(max_range_m > 0.0, fmt::format("max_range_m must be > 0 (got {})", max_range_m));
  require(min_diameter_m > 0.0 && max_diameter_m > min_diameter_m,
          fmt::format("need 0 < min_diameter_m < max_diameter_m (got {} and {})", min_diameter_m, max_diameter_m));
  require(max_rms_residual_m > 0.0, fmt::format("max_rms_residual_m must be > 0 (got {})", max_rms_residual_m));
  require(min_arc_rad >= 0.0 && min_arc_rad < 2.0 * M_PI,
          fmt::format("min_arc_rad must lie in [0, 2π) (got {})", min_arc_rad));
  require(max_radius_sigma_m > 0.0, fmt::format("max_radius_sigma_m must be > 0 (got {})", max_radius_sigma_m));
  require(noise_floor_m >= 0.0 && min_sigma_m >= 0.0, "noise_floor_m and min_sigma_m must be >= 0");
}

std::uint32_t majority_object_id(const LaserScan& scan, const std::vector<std::size_t>& beams) {
  std::vector<std::uint32_t> ids;
  ids.reserve(beams.size());
  for (std::size_t i : beams) {
    if (i < scan.object_id.size() && scan.object_id[i] != 0) ids.push_back(scan.object_id[i]);
  }
  return most_frequent_id(ids);
}

std::uint32_t most_frequent_id(std::vector<std::uint32_t>& ids) {
  std::sort(ids.begin(), ids.end());
  std::uint32_t best = 0;
  std::size_t best_count = 0;
  for (std::size_t a = 0; a < ids.size();) {
    std::size_t b = a;
    while (b < ids.size() && ids[b] == ids[a]) ++b;
    if (b - a > best_count) {
      best = ids[a];
      best_count = b - a;
    }
    a = b;
  }
  return best;
}

std::vector<ScanSegment> segment_scan(const LaserScan& scan, const TreeDetectorOptions& config,
                                      TreeDetectorStats* stats) {
  std::vector<ScanSegment> segments;
  const std::size_t n = std::min(scan.range_m.size(), scan.azimuth_rad.size());
  ScanSegment current;
  Vec2 last = Vec2::Zero();
  std::int64_t gap = 0;
  auto close = [&] {
    if (!current.beams.empty()) segments.push_back(std::move(current));
    current = ScanSegment{};
  };
  for (std::size_t i = 0; i < n; ++i) {
    const float r = scan.range_m[i];
    if (!valid_range(r)) {
      if (stats != nullptr && !std::isinf(r)) ++stats->invalid_ranges;
      if (++gap > config.max_gap_beams) close();
      continue;
    }
    const Vec2 p = planar_point(scan, i);
    if (!current.beams.empty()) {
      const double range = std::max(static_cast<double>(r), last.norm());
      if ((p - last).norm() > config.jump_m + config.jump_per_m * range) close();
    }
    current.beams.push_back(i);
    last = p;
    gap = 0;
  }
  close();
  if (stats != nullptr) stats->segments += segments.size();
  return segments;
}

LandmarkObservations detect_trees(const LaserScan& scan, const Isometry3& T_robot_sensor,
                                  const TreeDetectorOptions& config, TreeDetectorStats* stats) {
  TreeDetectorStats local;
  TreeDetectorStats& st = stats != nullptr ? *stats : local;
  ++st.scans;
  LandmarkObservations out;
  const Vec2 origin = Vec2::Zero();
  const Mat3 R = T_robot_sensor.linear();
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  const Eigen::Matrix2d R2 = Eigen::Rotation2Dd(yaw).toRotationMatrix();
  std::vector<Vec2> points;
  for (const ScanSegment& seg : segment_scan(scan, config, &st)) {
    if (seg.beams.size() < static_cast<std::size_t>(config.min_points)) continue;
    points.clear();
    double mean_range = 0.0;
    for (std::size_t i : seg.beams) {
      points.push_back(planar_point(scan, i));
      mean_range += points.back().norm();
    }
    mean_range /= static_cast<double>(points.size());
    if (mean_range > config.max_range_m) continue;
    if ((points.front() - points.back()).norm() > config.max_diameter_m) continue;
    ++st.candidates;
    const CircleFit fit = fit_circle(points, config.noise_floor_m, &origin);
    if (!fit.ok) {
      ++st.rejected_fit;
      continue;
    }
    const double diameter = 2.0 * fit.radius_m;
    if (diameter < config.min_diameter_m || diameter > config.max_diameter_m) {
      ++st.rejected_diameter;
      continue;
    }
    if (fit.rms_residual_m > config.max_rms_residual_m) {
      ++st.rejected_residual;
      continue;
    }
    if (fit.centre.norm() <= mean_range || std::sqrt(std::max(0.0, fit.covariance[8])) > config.max_radius_sigma_m) {
      ++st.rejected_fit;
      continue;
    }
    if (arc_extent(points, fit.centre) < config.min_arc_rad) {
      ++st.rejected_arc;
      continue;
    }
    const Vec3 c_robot = T_robot_sensor * Vec3(fit.centre.x(), fit.centre.y(), 0.0);
    Eigen::Matrix2d cov_s;
    cov_s << fit.covariance[0], fit.covariance[1], fit.covariance[3], fit.covariance[4];
    Eigen::Matrix2d cov_r = R2 * cov_s * R2.transpose();
    cov_r.diagonal().array() += config.min_sigma_m * config.min_sigma_m;
    LandmarkObservation o;
    o.landmark_class = "tree";
    o.x_m = c_robot.x();
    o.y_m = c_robot.y();
    o.range_m = std::hypot(o.x_m, o.y_m);
    o.bearing_rad = std::atan2(o.y_m, o.x_m);
    o.diameter_m = diameter;
    o.covariance = {cov_r(0, 0), cov_r(0, 1), cov_r(1, 0), cov_r(1, 1)};
    o.truth_id = majority_object_id(scan, seg.beams);
    out.landmarks.push_back(std::move(o));
    ++st.detections;
  }
  return out;
}

// ---- component ----

LaserTreeDetector::LaserTreeDetector(const ComponentContext& ctx)
    : LaserLandmarkDetector(ctx, "2D laser scan in the sensor frame", "detected trunks in the robot frame (class tree)") {
  bind("jump_m", options_.jump_m).unit("m").range(1e-4, 100.0).doc("segment break: fixed part of the point distance");
  bind("jump_per_m", options_.jump_per_m).range(0.0, 10.0).doc("segment break: growth of the break distance per metre of range");
  bind("max_gap_beams", options_.max_gap_beams).range(0, 1000).doc("beams without return tolerated inside a segment");
  bind("min_points", options_.min_points).range(3, 100000).doc("fewest points of a trunk segment");
  bind("max_range_m", options_.max_range_m).unit("m").range(1e-3, 1e5).doc("segments farther than this are ignored");
  bind("min_diameter_m", options_.min_diameter_m).unit("m").range(1e-3, 100.0).doc("smallest accepted trunk diameter");
  bind("max_diameter_m", options_.max_diameter_m).unit("m").range(1e-3, 100.0).doc("largest accepted trunk diameter");
  bind("max_rms_residual_m", options_.max_rms_residual_m).unit("m").range(1e-6, 10.0).doc("largest RMS circle fit residual");
  bind("min_arc_rad", options_.min_arc_rad).unit("rad").range(0.0, 6.28).doc("smallest arc of the points seen from the fitted centre");
  bind("max_radius_sigma_m", options_.max_radius_sigma_m).unit("m").range(1e-6, 100.0).doc("largest 1σ uncertainty of the fitted radius");
  bind("noise_floor_m", options_.noise_floor_m).unit("m").range(0.0, 10.0).doc("lower bound of the residual σ in the covariance");
  bind("min_sigma_m", options_.min_sigma_m).unit("m").range(0.0, 10.0).doc("added in quadrature to the position σ");
}

void LaserTreeDetector::configure() { configure_detector(options_); }

LandmarkObservations LaserTreeDetector::detect(const LaserScan& scan, const Isometry3& T_base_sensor) {
  return detect_trees(scan, T_base_sensor, options_, &stats_);
}

nlohmann::json LaserTreeDetector::report() const {
  return {{"scans", stats_.scans},
          {"segments", stats_.segments},
          {"candidates", stats_.candidates},
          {"detections", stats_.detections},
          {"detections_per_scan",
           stats_.scans > 0 ? static_cast<double>(stats_.detections) / static_cast<double>(stats_.scans) : 0.0},
          {"rejected_diameter", stats_.rejected_diameter},
          {"rejected_residual", stats_.rejected_residual},
          {"rejected_arc", stats_.rejected_arc},
          {"rejected_fit", stats_.rejected_fit},
          {"invalid_ranges", stats_.invalid_ranges}};
}

}  // namespace vtb::perception
