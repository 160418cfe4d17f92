#pragma once
// perception.laser_rock_detector: rocks in a 3D scan (a spinning lidar) or a tilted 2D scan.
//
//  1. Points: every beam with a return, into base_link by the laser's full mount pose (looked up
//     in the frame tree by the scan's frame, laser_detector.hpp). Rocks are
//     looked for within max_range_m (horizontally); points up to ground_radius_m farther still
//     support the ground estimate, so a rock at the range limit has ground around it.
//  2. Ground: the lowest point of every ground_cell_m cell; for each cell, a local plane
//     z = a + b·dx + c·dy fitted by least squares to the cell minima within ground_radius_m,
//     refitted ground_iterations times on the minima no higher than 5 cm above the previous plane
//     (a lower envelope: rocks lift cell minima, never lower them). The slopes carry a weak prior
//     towards level ground, so a single line of minima (a 2D scan) still gives a plane.
//  3. Obstacle points: higher than above_ground_m over the local plane.
//  4. Clusters: obstacle points joined when they lie in 8-neighbouring cells of a cluster_cell_m
//     grid (horizontal); clusters with fewer than min_points points are dropped.
//  5. Footprint and size: PCA of the cluster's horizontal points gives an ellipse (axes, extents
//     along them). The diameter is the larger of the major extent and the extent across the line
//     of sight (the laser sees the near face, whose width is the rock's width), widened by one
//     beam spacing at that range. The height is the highest point above the local ground.
//  6. Centre: the cluster centroid moved away from the sensor by half the difference between the
//     diameter and the extent along the line of sight (the unseen back of the rock).
//  7. Rejection: diameter outside [min_diameter_m, max_diameter_m], height outside
//     [min_height_m, max_height_m].
//  Output: class "rock", centre (x, y) in base_link, diameter, covariance = the PCA
//  covariance of the points / n plus min_sigma_m² on the diagonal, truth_id = majority object_id
//  of the cluster's beams (0 if none; scoring only).

#include <cstdint>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/perception/laser_detector.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

struct RockDetectorOptions {
  double max_range_m = 25.0;       // rocks farther (horizontally, from the laser) are not looked for
  double ground_cell_m = 0.5;      // cell of the lowest-point grid
  double ground_radius_m = 2.0;    // neighbourhood of the local ground plane fit
  std::int64_t ground_iterations = 3;  // lower-envelope refits
  double above_ground_m = 0.08;    // obstacle points are higher than this over the ground
  double cluster_cell_m = 0.25;    // clustering grid (8-connected cells join)
  std::int64_t min_points = 4;     // fewest points of a rock
  double min_diameter_m = 0.25;    // accepted rock sizes
  double max_diameter_m = 4.0;
  double min_height_m = 0.1;
  double max_height_m = 3.0;
  double min_sigma_m = 0.05;       // added (squared) to the position covariance diagonal
  /// Throws InputError naming the field.
  void validate() const;
};

struct RockDetectorStats {
  std::uint64_t scans = 0;
  std::uint64_t points = 0;           // returns within range
  std::uint64_t obstacle_points = 0;  // above the ground threshold
  std::uint64_t clusters = 0;         // with at least min_points
  std::uint64_t detections = 0;
  std::uint64_t rejected_size = 0;
  std::uint64_t invalid_ranges = 0;
};

/// The detector on one scan. `T_robot_sensor` is the laser's mount pose on the base.
[[nodiscard]] LandmarkObservations detect_rocks(const LaserScan& scan, const Isometry3& T_robot_sensor,
                                                const RockDetectorOptions& config, RockDetectorStats* stats = nullptr);

class LaserRockDetector final : public LaserLandmarkDetector {
 public:
  explicit LaserRockDetector(const ComponentContext& ctx);
  void configure() override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  [[nodiscard]] LandmarkObservations detect(const LaserScan& scan, const Isometry3& T_base_sensor) override;

  RockDetectorOptions options_;  // the parameters write into it (bind)
  RockDetectorStats stats_;
};

}  // namespace vtb::perception
