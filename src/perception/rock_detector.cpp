#include "vtb/perception/rock_detector.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "vtb/core/error.hpp"
#include "vtb/perception/tree_detector.hpp"
#include "vtb/sensors/sim/mounted.hpp"

namespace vtb::perception {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

using CellKey = std::int64_t;

CellKey cell_key(std::int64_t ix, std::int64_t iy) { return (ix << 32) ^ (iy & 0xFFFFFFFFLL); }

std::int64_t cell_index(double v, double cell) { return static_cast<std::int64_t>(std::floor(v / cell)); }

struct GroundCell {
  double z_min = 0.0;
  Vec2 xy_min = Vec2::Zero();  // where the lowest point lies
  bool fitted = false;
  Eigen::Vector3d plane = Eigen::Vector3d::Zero();  // z = a + b (x - cx) + c (y - cy), about the cell centre
  Vec2 centre = Vec2::Zero();
};

// The local plane for one cell from the minima of the cells around it.
Eigen::Vector3d fit_local_plane(const std::unordered_map<CellKey, GroundCell>& cells, std::int64_t ix, std::int64_t iy,
                                const Vec2& centre, const RockDetectorConfig& config) {
  const auto reach = static_cast<std::int64_t>(std::ceil(config.ground_radius_m / config.ground_cell_m));
  struct Sample {
    double dx, dy, z;
  };
  std::vector<Sample> samples;
  const double r2 = config.ground_radius_m * config.ground_radius_m;
  for (std::int64_t jx = ix - reach; jx <= ix + reach; ++jx) {
    for (std::int64_t jy = iy - reach; jy <= iy + reach; ++jy) {
      const auto it = cells.find(cell_key(jx, jy));
      if (it == cells.end()) continue;
      const Vec2 d = it->second.xy_min - centre;
      if (d.squaredNorm() > r2) continue;
      samples.push_back({d.x(), d.y(), it->second.z_min});
    }
  }
  Eigen::Vector3d plane(0.0, 0.0, 0.0);
  if (samples.empty()) return plane;
  // Prior on the slopes: as if there were samples pulling b and c to zero at ±0.5 m.
  constexpr double kSlopePrior_m2 = 0.25;
  std::vector<char> use(samples.size(), 1);
  const auto iterations = std::max<std::int64_t>(1, config.ground_iterations);
  for (std::int64_t it = 0; it <= iterations; ++it) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    double n = 0.0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      if (use[k] == 0) continue;
      const Eigen::Vector3d row(1.0, samples[k].dx, samples[k].dy);
      A += row * row.transpose();
      b += row * samples[k].z;
      n += 1.0;
    }
    if (n == 0.0) break;
    A(1, 1) += kSlopePrior_m2 * std::max(1.0, n * 0.1);
    A(2, 2) += kSlopePrior_m2 * std::max(1.0, n * 0.1);
    plane = A.ldlt().solve(b);
    if (it == iterations) break;
    // Lower envelope: keep the minima near or below the plane.
    std::size_t kept = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const double res = samples[k].z - (plane[0] + plane[1] * samples[k].dx + plane[2] * samples[k].dy);
      use[k] = res < 0.05 ? 1 : 0;
      kept += use[k];
    }
    if (kept < 3) std::fill(use.begin(), use.end(), 1);
  }
  return plane;
}

}  // namespace

void RockDetectorConfig::validate() const {
  require(max_range_m > 0.0, fmt::format("max_range_m must be > 0 (got {})", max_range_m));
  require(ground_cell_m > 0.0, fmt::format("ground_cell_m must be > 0 (got {})", ground_cell_m));
  require(ground_radius_m >= ground_cell_m,
          fmt::format("ground_radius_m ({}) must be at least ground_cell_m ({})", ground_radius_m, ground_cell_m));
  require(ground_iterations >= 0, "ground_iterations must be >= 0");
  require(above_ground_m > 0.0, fmt::format("above_ground_m must be > 0 (got {})", above_ground_m));
  require(cluster_cell_m > 0.0, fmt::format("cluster_cell_m must be > 0 (got {})", cluster_cell_m));
  require(min_points >= 1, "min_points must be >= 1");
  require(min_diameter_m >= 0.0 && max_diameter_m > min_diameter_m,
          fmt::format("need 0 <= min_diameter_m < max_diameter_m (got {} and {})", min_diameter_m, max_diameter_m));
  require(min_height_m >= 0.0 && max_height_m > min_height_m,
          fmt::format("need 0 <= min_height_m < max_height_m (got {} and {})", min_height_m, max_height_m));
  require(min_sigma_m >= 0.0, "min_sigma_m must be >= 0");
}

LandmarkObservations detect_rocks(const LaserScan& scan, const Isometry3& T_robot_sensor,
                                  const RockDetectorConfig& config, RockDetectorStats* stats) {
  RockDetectorStats local;
  RockDetectorStats& st = stats != nullptr ? *stats : local;
  ++st.scans;
  LandmarkObservations out;
  const std::size_t n = std::min({scan.range_m.size(), scan.azimuth_rad.size(), scan.elevation_rad.size()});
  const Vec3 sensor_robot = T_robot_sensor.translation();

  // 1. Points in the robot frame.
  std::vector<Vec3> points;
  std::vector<std::size_t> beam_of;
  points.reserve(n);
  beam_of.reserve(n);
  const double max_r2 = config.max_range_m * config.max_range_m;
  float az_min = 0.0F;
  float az_max = 0.0F;
  std::size_t first_layer_beams = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 0 || scan.azimuth_rad[i] < az_min) az_min = scan.azimuth_rad[i];
    if (i == 0 || scan.azimuth_rad[i] > az_max) az_max = scan.azimuth_rad[i];
    if (scan.elevation_rad[i] == scan.elevation_rad[0]) ++first_layer_beams;
    const float r = scan.range_m[i];
    if (!std::isfinite(r) || r < 0.0F) {
      if (!std::isinf(r)) ++st.invalid_ranges;
      continue;
    }
    const double az = scan.azimuth_rad[i];
    const double el = scan.elevation_rad[i];
    const Vec3 p_sensor(r * std::cos(el) * std::cos(az), r * std::cos(el) * std::sin(az), r * std::sin(el));
    const Vec3 p = T_robot_sensor * p_sensor;
    if ((p.head<2>() - sensor_robot.head<2>()).squaredNorm() > max_r2) continue;
    points.push_back(p);
    beam_of.push_back(i);
  }
  st.points += points.size();
  const double az_step =
      first_layer_beams > 1 ? static_cast<double>(az_max - az_min) / static_cast<double>(first_layer_beams - 1) : 0.0;

  // 2. Ground: lowest point per cell, then a local plane per cell.
  std::unordered_map<CellKey, GroundCell> cells;
  std::vector<CellKey> key_of(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const std::int64_t ix = cell_index(points[k].x(), config.ground_cell_m);
    const std::int64_t iy = cell_index(points[k].y(), config.ground_cell_m);
    key_of[k] = cell_key(ix, iy);
    auto [it, inserted] = cells.try_emplace(key_of[k]);
    if (inserted || points[k].z() < it->second.z_min) {
      it->second.z_min = points[k].z();
      it->second.xy_min = points[k].head<2>();
    }
    if (inserted) {
      it->second.centre = Vec2((static_cast<double>(ix) + 0.5) * config.ground_cell_m,
                               (static_cast<double>(iy) + 0.5) * config.ground_cell_m);
    }
  }
  auto ground_at = [&](std::size_t k) {
    GroundCell& cell = cells.at(key_of[k]);
    if (!cell.fitted) {
      const std::int64_t ix = cell_index(cell.centre.x(), config.ground_cell_m);
      const std::int64_t iy = cell_index(cell.centre.y(), config.ground_cell_m);
      cell.plane = fit_local_plane(cells, ix, iy, cell.centre, config);
      cell.fitted = true;
    }
    const Vec2 d = points[k].head<2>() - cell.centre;
    return cell.plane[0] + cell.plane[1] * d.x() + cell.plane[2] * d.y();
  };

  // 3. Obstacle points.
  std::vector<std::size_t> obstacle;
  std::vector<double> height_of(points.size(), 0.0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    height_of[k] = points[k].z() - ground_at(k);
    if (height_of[k] > config.above_ground_m) obstacle.push_back(k);
  }
  st.obstacle_points += obstacle.size();

  // 4. Clusters on an 8-connected grid, grown from the points in beam order (deterministic).
  std::unordered_map<CellKey, std::vector<std::size_t>> occupied;
  std::vector<CellKey> obstacle_key(obstacle.size());
  for (std::size_t m = 0; m < obstacle.size(); ++m) {
    const Vec3& p = points[obstacle[m]];
    obstacle_key[m] = cell_key(cell_index(p.x(), config.cluster_cell_m), cell_index(p.y(), config.cluster_cell_m));
    occupied[obstacle_key[m]].push_back(obstacle[m]);
  }
  std::unordered_map<CellKey, bool> visited;
  for (std::size_t m = 0; m < obstacle.size(); ++m) {
    if (visited[obstacle_key[m]]) continue;
    std::vector<std::size_t> members;
    std::vector<std::pair<std::int64_t, std::int64_t>> stack;
    const Vec3& p0 = points[obstacle[m]];
    stack.emplace_back(cell_index(p0.x(), config.cluster_cell_m), cell_index(p0.y(), config.cluster_cell_m));
    visited[obstacle_key[m]] = true;
    while (!stack.empty()) {
      const auto [cx, cy] = stack.back();
      stack.pop_back();
      const auto& in_cell = occupied.at(cell_key(cx, cy));
      members.insert(members.end(), in_cell.begin(), in_cell.end());
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
          const CellKey k = cell_key(cx + dx, cy + dy);
          if (occupied.find(k) == occupied.end()) continue;
          bool& seen = visited[k];
          if (seen) continue;
          seen = true;
          stack.emplace_back(cx + dx, cy + dy);
        }
      }
    }
    if (members.size() < static_cast<std::size_t>(config.min_points)) continue;
    ++st.clusters;
    std::sort(members.begin(), members.end());

    // 5. Footprint by PCA.
    Vec2 mean = Vec2::Zero();
    double height = 0.0;
    for (std::size_t k : members) {
      mean += points[k].head<2>();
      height = std::max(height, height_of[k]);
    }
    const double count = static_cast<double>(members.size());
    mean /= count;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (std::size_t k : members) {
      const Vec2 d = points[k].head<2>() - mean;
      cov += d * d.transpose();
    }
    cov /= count;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Vec2 major = eig.eigenvectors().col(1);
    Vec2 los = mean - sensor_robot.head<2>();
    const double range = los.norm();
    los = range > 1e-9 ? Vec2(los / range) : Vec2(1.0, 0.0);
    const Vec2 across(-los.y(), los.x());
    auto extent = [&](const Vec2& axis) {
      double lo = 0.0;
      double hi = 0.0;
      for (std::size_t k : members) {
        const double s = (points[k].head<2>() - mean).dot(axis);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
      return hi - lo;
    };
    const double diameter = std::max(extent(major), extent(across)) + range * az_step;
    const double depth = extent(los);
    if (diameter < config.min_diameter_m || diameter > config.max_diameter_m || height < config.min_height_m ||
        height > config.max_height_m) {
      ++st.rejected_size;
      continue;
    }
    // 6. Centre behind the seen face.
    const Vec2 centre = mean + los * std::max(0.0, 0.5 * (diameter - depth));
    Eigen::Matrix2d cov_centre = cov / count;
    cov_centre.diagonal().array() += config.min_sigma_m * config.min_sigma_m;
    std::vector<std::size_t> beams;
    beams.reserve(members.size());
    for (std::size_t k : members) beams.push_back(beam_of[k]);
    LandmarkObservation o;
    o.landmark_class = "rock";
    o.x_m = centre.x();
    o.y_m = centre.y();
    o.range_m = centre.norm();
    o.bearing_rad = std::atan2(centre.y(), centre.x());
    o.diameter_m = diameter;
    o.covariance = {cov_centre(0, 0), cov_centre(0, 1), cov_centre(1, 0), cov_centre(1, 1)};
    o.truth_id = majority_object_id(scan, beams);
    out.landmarks.push_back(std::move(o));
    ++st.detections;
  }
  return out;
}

// ---- component ----

LaserRockDetector::LaserRockDetector(const ComponentContext& ctx)
    : Component(ctx),
      x_(param<double>("x_m", 0.0).unit("m").range(-100.0, 100.0).doc("laser mount, forward (set to the laser's mounting)")),
      y_(param<double>("y_m", 0.0).unit("m").range(-100.0, 100.0).doc("laser mount, left (set to the laser's mounting)")),
      z_(param<double>("z_m", 0.0).unit("m").range(-100.0, 100.0).doc("laser mount, up (set to the laser's mounting)")),
      roll_(param<double>("roll_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("laser mount roll (set to the laser's mounting)")),
      pitch_(param<double>("pitch_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("laser mount pitch, positive looks down (set to the laser's mounting)")),
      yaw_(param<double>("yaw_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("laser mount yaw (set to the laser's mounting)")),
      max_range_(param<double>("max_range_m", 25.0).unit("m").range(1e-3, 1e5).doc("points farther (horizontally) are ignored")),
      ground_cell_(param<double>("ground_cell_m", 0.5).unit("m").range(1e-3, 100.0).doc("cell of the lowest-point ground grid")),
      ground_radius_(param<double>("ground_radius_m", 2.0).unit("m").range(1e-3, 1000.0).doc("neighbourhood of the local ground plane fit")),
      ground_iterations_(param<std::int64_t>("ground_iterations", 3).range(0, 100).doc("lower-envelope refits of the ground plane")),
      above_ground_(param<double>("above_ground_m", 0.08).unit("m").range(1e-4, 100.0).doc("obstacle points are higher than this over the ground")),
      cluster_cell_(param<double>("cluster_cell_m", 0.25).unit("m").range(1e-3, 100.0).doc("clustering grid; 8-connected cells join")),
      min_points_(param<std::int64_t>("min_points", 4).range(1, 1000000).doc("fewest points of a rock")),
      min_diameter_(param<double>("min_diameter_m", 0.25).unit("m").range(0.0, 100.0).doc("smallest accepted rock diameter")),
      max_diameter_(param<double>("max_diameter_m", 4.0).unit("m").range(1e-3, 1000.0).doc("largest accepted rock diameter")),
      min_height_(param<double>("min_height_m", 0.1).unit("m").range(0.0, 100.0).doc("smallest accepted height above the ground")),
      max_height_(param<double>("max_height_m", 3.0).unit("m").range(1e-3, 1000.0).doc("largest accepted height above the ground")),
      min_sigma_(param<double>("min_sigma_m", 0.05).unit("m").range(0.0, 10.0).doc("added in quadrature to the position σ")) {}

void LaserRockDetector::configure() {
  config_.max_range_m = max_range_.value();
  config_.ground_cell_m = ground_cell_.value();
  config_.ground_radius_m = ground_radius_.value();
  config_.ground_iterations = ground_iterations_.value();
  config_.above_ground_m = above_ground_.value();
  config_.cluster_cell_m = cluster_cell_.value();
  config_.min_points = min_points_.value();
  config_.min_diameter_m = min_diameter_.value();
  config_.max_diameter_m = max_diameter_.value();
  config_.min_height_m = min_height_.value();
  config_.max_height_m = max_height_.value();
  config_.min_sigma_m = min_sigma_.value();
  try {
    config_.validate();
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} ({}): {}", name(), type(), e.message()), std::nullopt, "fix the parameter");
  }
  T_robot_sensor_ =
      sim::mount_transform(x_.value(), y_.value(), z_.value(), roll_.value(), pitch_.value(), yaw_.value());
}

void LaserRockDetector::react(TimeNs) {
  scan_.consume([&](const Sample<LaserScan>& s) {
    landmarks_.publish(s.stamp, detect_rocks(s.value(), T_robot_sensor_, config_, &stats_));
  });
}

nlohmann::json LaserRockDetector::report() const {
  return {{"scans", stats_.scans},
          {"points", stats_.points},
          {"obstacle_points", stats_.obstacle_points},
          {"clusters", stats_.clusters},
          {"detections", stats_.detections},
          {"detections_per_scan",
           stats_.scans > 0 ? static_cast<double>(stats_.detections) / static_cast<double>(stats_.scans) : 0.0},
          {"rejected_size", stats_.rejected_size},
          {"invalid_ranges", stats_.invalid_ranges}};
}

}  // namespace vtb::perception
