#include "vtb/perception/rock_detector.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "vtb/core/error.hpp"
#include "vtb/perception/local_ground.hpp"
#include "vtb/perception/tree_detector.hpp"

namespace vtb::perception {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

// ---- the seven steps of the header ----

/// 1. The beams with a return, in the robot frame, out to max_range_m + ground_radius_m.
struct RobotPoints {
  std::vector<Vec3> points;
  std::vector<std::size_t> beam_of;  // the beam of each point
  double az_step = 0.0;              // azimuth spacing of the beams of the first layer
};

RobotPoints robot_frame_points(const LaserScan& scan, const Isometry3& T_robot_sensor, const RockDetectorOptions& config,
                               RockDetectorStats& st) {
  const std::size_t n = std::min({scan.range_m.size(), scan.azimuth_rad.size(), scan.elevation_rad.size()});
  const Vec3 sensor_robot = T_robot_sensor.translation();
  RobotPoints out;
  out.points.reserve(n);
  out.beam_of.reserve(n);
  // Points up to ground_radius_m beyond max_range_m still support the ground estimate.
  const double ground_range_m = config.max_range_m + config.ground_radius_m;
  const double max_r2 = ground_range_m * ground_range_m;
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
    out.points.push_back(p);
    out.beam_of.push_back(i);
  }
  out.az_step =
      first_layer_beams > 1 ? static_cast<double>(az_max - az_min) / static_cast<double>(first_layer_beams - 1) : 0.0;
  return out;
}

/// 3. The obstacle points: within max_range_m and higher than above_ground_m over the ground.
struct Obstacles {
  std::vector<std::size_t> points;  // indices into the robot-frame points, in beam order
  std::vector<double> height_of;    // per point: height over the ground (0 beyond max_range_m)
};

Obstacles obstacle_points(const std::vector<Vec3>& points, const Vec2& sensor_xy, LocalGround& ground,
                          const RockDetectorOptions& config) {
  const double detect_r2 = config.max_range_m * config.max_range_m;
  Obstacles out;
  out.height_of.assign(points.size(), 0.0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    if ((points[k].head<2>() - sensor_xy).squaredNorm() > detect_r2) continue;
    out.height_of[k] = points[k].z() - ground.height_at(points[k].head<2>());
    if (out.height_of[k] > config.above_ground_m) out.points.push_back(k);
  }
  return out;
}

/// 4. The clusters: obstacle points in 8-neighbouring cells of a cluster_cell_m grid, grown from
/// the points in beam order (deterministic); those of at least min_points, each sorted.
std::vector<std::vector<std::size_t>> clusters_of(const std::vector<Vec3>& points, const std::vector<std::size_t>& obstacle,
                                                  const Vec2& sensor_xy, const RockDetectorOptions& config) {
  const Grid cluster_grid(sensor_xy, config.max_range_m + config.cluster_cell_m, config.cluster_cell_m);
  std::vector<std::int32_t> head(cluster_grid.size(), -1);  // first obstacle point per cell (linked list)
  std::vector<std::int32_t> next(obstacle.size(), -1);
  std::vector<std::size_t> obstacle_cell(obstacle.size());
  for (std::size_t m = obstacle.size(); m-- > 0;) {
    const Vec3& p = points[obstacle[m]];
    obstacle_cell[m] = cluster_grid.index(cluster_grid.ix(p.x()), cluster_grid.iy(p.y()));
    next[m] = head[obstacle_cell[m]];
    head[obstacle_cell[m]] = static_cast<std::int32_t>(m);
  }
  std::vector<std::vector<std::size_t>> clusters;
  std::vector<char> visited(cluster_grid.size(), 0);
  std::vector<std::size_t> members;
  std::vector<std::size_t> stack;
  for (std::size_t m = 0; m < obstacle.size(); ++m) {
    if (visited[obstacle_cell[m]] != 0) continue;
    members.clear();
    stack.assign(1, obstacle_cell[m]);
    visited[obstacle_cell[m]] = 1;
    while (!stack.empty()) {
      const std::size_t c = stack.back();
      stack.pop_back();
      for (std::int32_t q = head[c]; q >= 0; q = next[static_cast<std::size_t>(q)]) {
        members.push_back(obstacle[static_cast<std::size_t>(q)]);
      }
      const auto cx = static_cast<std::int64_t>(c) % cluster_grid.n;
      const auto cy = static_cast<std::int64_t>(c) / cluster_grid.n;
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const std::int64_t x = cx + dx;
          const std::int64_t y = cy + dy;
          if (x < 0 || y < 0 || x >= cluster_grid.n || y >= cluster_grid.n) continue;
          const std::size_t k = cluster_grid.index(x, y);
          if (head[k] < 0 || visited[k] != 0) continue;
          visited[k] = 1;
          stack.push_back(k);
        }
      }
    }
    if (members.size() < static_cast<std::size_t>(config.min_points)) continue;
    std::sort(members.begin(), members.end());
    clusters.push_back(members);
  }
  return clusters;
}

/// 5. Footprint and size of one cluster.
struct Footprint {
  Vec2 mean = Vec2::Zero();                      // centroid of the points (horizontal)
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();  // their covariance
  Vec2 los = Vec2::UnitX();                      // unit line of sight from the sensor to the centroid
  double diameter = 0.0;
  double depth = 0.0;   // extent along the line of sight
  double height = 0.0;  // highest point over the local ground
};

Footprint footprint_of(const std::vector<std::size_t>& members, const RobotPoints& robot, const Obstacles& obstacles,
                       const Vec2& sensor_xy) {
  const std::vector<Vec3>& points = robot.points;
  Footprint f;
  for (std::size_t k : members) {
    f.mean += points[k].head<2>();
    f.height = std::max(f.height, obstacles.height_of[k]);
  }
  const double count = static_cast<double>(members.size());
  f.mean /= count;
  for (std::size_t k : members) {
    const Vec2 d = points[k].head<2>() - f.mean;
    f.cov += d * d.transpose();
  }
  f.cov /= count;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(f.cov);
  const Vec2 major = eig.eigenvectors().col(1);
  Vec2 los = f.mean - sensor_xy;
  const double range = los.norm();
  los = range > 1e-9 ? Vec2(los / range) : Vec2(1.0, 0.0);
  const Vec2 across(-los.y(), los.x());
  auto extent = [&](const Vec2& axis) {
    double lo = 0.0;
    double hi = 0.0;
    for (std::size_t k : members) {
      const double s = (points[k].head<2>() - f.mean).dot(axis);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
    return hi - lo;
  };
  f.los = los;
  f.diameter = std::max(extent(major), extent(across)) + range * robot.az_step;
  f.depth = extent(los);
  return f;
}

/// 6. The centre: the centroid moved away from the sensor behind the seen face.
Vec2 centre_of(const Footprint& f) { return f.mean + f.los * std::max(0.0, 0.5 * (f.diameter - f.depth)); }

/// 7. Rejection by size.
bool plausible_rock(const Footprint& f, const RockDetectorOptions& config) {
  return !(f.diameter < config.min_diameter_m || f.diameter > config.max_diameter_m || f.height < config.min_height_m ||
           f.height > config.max_height_m);
}

/// The output of one accepted cluster.
LandmarkObservation rock_observation(const LaserScan& scan, const std::vector<std::size_t>& members,
                                     const RobotPoints& robot, const Footprint& f, const Vec2& centre,
                                     const RockDetectorOptions& config) {
  Eigen::Matrix2d cov_centre = f.cov / static_cast<double>(members.size());
  cov_centre.diagonal().array() += config.min_sigma_m * config.min_sigma_m;
  std::vector<std::size_t> beams;
  beams.reserve(members.size());
  for (std::size_t k : members) beams.push_back(robot.beam_of[k]);
  LandmarkObservation o;
  o.landmark_class = "rock";
  o.x_m = centre.x();
  o.y_m = centre.y();
  o.range_m = centre.norm();
  o.bearing_rad = std::atan2(centre.y(), centre.x());
  o.diameter_m = f.diameter;
  o.covariance = {cov_centre(0, 0), cov_centre(0, 1), cov_centre(1, 0), cov_centre(1, 1)};
  o.truth_id = majority_object_id(scan, beams);
  return o;
}

}  // namespace

void RockDetectorOptions::validate() const {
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
                                  const RockDetectorOptions& config, RockDetectorStats* stats) {
  RockDetectorStats local;
  RockDetectorStats& st = stats != nullptr ? *stats : local;
  ++st.scans;
  const Vec2 sensor_xy = T_robot_sensor.translation().head<2>();
  const RobotPoints robot = robot_frame_points(scan, T_robot_sensor, config, st);       // 1. points
  LocalGround ground(robot.points, sensor_xy, config.max_range_m + config.ground_radius_m,
                     GroundOptions{config.ground_cell_m, config.ground_radius_m, config.ground_iterations});  // 2. ground
  const Obstacles obstacles = obstacle_points(robot.points, sensor_xy, ground, config);  // 3. obstacle points
  st.points += robot.points.size();
  st.obstacle_points += obstacles.points.size();
  LandmarkObservations out;
  for (const auto& members : clusters_of(robot.points, obstacles.points, sensor_xy, config)) {  // 4. clusters
    ++st.clusters;
    const Footprint footprint = footprint_of(members, robot, obstacles, sensor_xy);  // 5. footprint and size
    const Vec2 centre = centre_of(footprint);                                          // 6. centre
    if (!plausible_rock(footprint, config)) {                                          // 7. rejection
      ++st.rejected_size;
      continue;
    }
    out.landmarks.push_back(rock_observation(scan, members, robot, footprint, centre, config));
    ++st.detections;
  }
  return out;
}

// ---- component ----

LaserRockDetector::LaserRockDetector(const ComponentContext& ctx)
    : LaserLandmarkDetector(ctx, "3D or tilted 2D laser scan in the sensor frame", "detected rocks in the robot frame (class rock)") {
  bind("max_range_m", options_.max_range_m).unit("m").range(1e-3, 1e5).doc("points farther (horizontally) are ignored");
  bind("ground_cell_m", options_.ground_cell_m).unit("m").range(1e-3, 100.0).doc("cell of the lowest-point ground grid");
  bind("ground_radius_m", options_.ground_radius_m).unit("m").range(1e-3, 1000.0).doc("neighbourhood of the local ground plane fit");
  bind("ground_iterations", options_.ground_iterations).range(0, 100).doc("lower-envelope refits of the ground plane");
  bind("above_ground_m", options_.above_ground_m).unit("m").range(1e-4, 100.0).doc("obstacle points are higher than this over the ground");
  bind("cluster_cell_m", options_.cluster_cell_m).unit("m").range(1e-3, 100.0).doc("clustering grid; 8-connected cells join");
  bind("min_points", options_.min_points).range(1, 1000000).doc("fewest points of a rock");
  bind("min_diameter_m", options_.min_diameter_m).unit("m").range(0.0, 100.0).doc("smallest accepted rock diameter");
  bind("max_diameter_m", options_.max_diameter_m).unit("m").range(1e-3, 1000.0).doc("largest accepted rock diameter");
  bind("min_height_m", options_.min_height_m).unit("m").range(0.0, 100.0).doc("smallest accepted height above the ground");
  bind("max_height_m", options_.max_height_m).unit("m").range(1e-3, 1000.0).doc("largest accepted height above the ground");
  bind("min_sigma_m", options_.min_sigma_m).unit("m").range(0.0, 10.0).doc("added in quadrature to the position σ");
}

void LaserRockDetector::configure() { configure_detector(options_); }

LandmarkObservations LaserRockDetector::detect(const LaserScan& scan, const Isometry3& T_base_sensor) {
  return detect_rocks(scan, T_base_sensor, options_, &stats_);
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
