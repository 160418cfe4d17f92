#pragma once
// perception.laser_tree_detector: tree trunks in a 2D laser scan.
//
//  1. Segmentation: beams in scan order; a segment ends where the distance between consecutive
//     points exceeds jump_m + jump_per_m · range (the threshold grows with range, as the beam
//     spacing does), or after more than max_gap_beams beams without a return.
//  2. Candidates: segments with at least min_points points, within max_range_m, whose chord (first
//     to last point) is no longer than max_diameter_m.
//  3. Circle fit (circle_fit.hpp): algebraic start, geometric Gauss–Newton refinement, the centre
//     kept on the far side of the points (the laser sees only the near arc).
//  4. Rejection: diameter outside [min_diameter_m, max_diameter_m], RMS residual above
//     max_rms_residual_m, arc (the points' angular extent seen from the fitted centre) below
//     min_arc_rad, a centre nearer the sensor than the points (concave), radius σ above
//     max_radius_sigma_m.
//  5. Output: the trunk centre in base_link from the laser's mount pose (x forward, y left,
//     the z of the centre dropped), class "tree", diameter 2r, covariance = fit covariance of the
//     centre (σ² from the residuals, floored by noise_floor_m) rotated into base_link, plus
//     min_sigma_m² on the diagonal. truth_id = the most frequent non-zero object_id among the
//     segment's beams (0 if none) — for scoring only, never used to detect.
// NaN, negative and infinite ranges are treated as beams without a return.

#include <cstdint>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/perception/laser_detector.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

struct TreeDetectorOptions {
  double jump_m = 0.10;            // segmentation: fixed part of the break distance (m)
  double jump_per_m = 0.03;        // segmentation: break distance growth per metre of range (m/m)
  std::int64_t max_gap_beams = 1;  // beams without return tolerated inside a segment
  std::int64_t min_points = 4;     // fewer points: not a candidate
  double max_range_m = 30.0;       // segments whose mean range is beyond are ignored
  double min_diameter_m = 0.08;    // accepted trunk diameters
  double max_diameter_m = 1.0;
  double max_rms_residual_m = 0.02;  // circle fit RMS orthogonal residual
  double min_arc_rad = 0.6;        // angular extent of the points seen from the fitted centre
  double max_radius_sigma_m = 0.1; // reject fits whose radius is this uncertain (1σ)
  double noise_floor_m = 0.01;     // lower bound of the residual σ used in the covariance
  double min_sigma_m = 0.02;       // added (squared) to the position covariance diagonal
  /// Throws InputError naming the field.
  void validate() const;
};

struct TreeDetectorStats {
  std::uint64_t scans = 0;
  std::uint64_t segments = 0;
  std::uint64_t candidates = 0;
  std::uint64_t detections = 0;
  std::uint64_t rejected_diameter = 0;
  std::uint64_t rejected_residual = 0;
  std::uint64_t rejected_arc = 0;
  std::uint64_t rejected_fit = 0;  // degenerate, concave or poorly determined fits
  std::uint64_t invalid_ranges = 0;  // NaN or negative ranges (treated as no return)
};

/// A segment of consecutive returns: indices into the scan.
struct ScanSegment {
  std::vector<std::size_t> beams;
};

/// Step 1 alone (tests): segments of a scan, points from range, azimuth and elevation.
[[nodiscard]] std::vector<ScanSegment> segment_scan(const LaserScan& scan, const TreeDetectorOptions& config,
                                                    TreeDetectorStats* stats = nullptr);

/// The whole detector on one scan. `T_robot_sensor` is the laser's mount pose on the base.
[[nodiscard]] LandmarkObservations detect_trees(const LaserScan& scan, const Isometry3& T_robot_sensor,
                                                const TreeDetectorOptions& config, TreeDetectorStats* stats = nullptr);

/// The majority non-zero object_id of some beams (0 if none); ties go to the smaller id.
[[nodiscard]] std::uint32_t majority_object_id(const LaserScan& scan, const std::vector<std::size_t>& beams);
/// The id that occurs most often in `ids` (the smallest of equally frequent ones; 0 for none).
/// Sorts `ids`.
[[nodiscard]] std::uint32_t most_frequent_id(std::vector<std::uint32_t>& ids);

class LaserTreeDetector final : public LaserLandmarkDetector {
 public:
  explicit LaserTreeDetector(const ComponentContext& ctx);
  void configure() override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  [[nodiscard]] LandmarkObservations detect(const LaserScan& scan, const Isometry3& T_base_sensor) override;

  TreeDetectorOptions options_;  // the parameters write into it (bind)
  TreeDetectorStats stats_;
};

}  // namespace vtb::perception
