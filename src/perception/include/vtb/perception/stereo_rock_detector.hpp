#pragma once
// Rocks from a disparity image, as the method describes:
//
//  0. Pixels whose match would lie left of the right image (column < disparity) were not seen by
//     the right camera: their estimates are dropped.
//  1. Unknown disparities (occlusion borders, pixels without texture, and those the disparity stage
//     filled) take the maximum disparity of the fill_block_px block around them: an occlusion
//     border is assigned to the foreground object, whose silhouette edge then lies where the
//     background starts.
//  2. Edges: Sobel gradients of that disparity; a pixel is an edge pixel when the gradient,
//     relative to the foreground (the largest) disparity of its 3x3 neighbourhood, is at least
//     edge_threshold per px (a strong one), or weak_edge_fraction of it (a weak one). A rock of height h seen from a camera h_c over the ground jumps in
//     depth at its top edge by about h / h_c (relative); the ground's own relative gradient is the
//     camera height over the distance squared, small.
//  3. Contours ordered by depth: edge pixels are taken nearest first (largest foreground
//     disparity); each untaken strong one starts a contour that grows over 8-neighbouring edge
//     pixels, strong or weak (hysteresis: the edge fades towards a rock's foot), whose foreground
//     disparity is within contour_tolerance (relative) of the seed's. A rock's
//     silhouette (its top and sides; its foot meets the ground at the same depth) becomes one
//     contour, apart from the rocks in front of or behind it.
//  4. The rock each contour outlines, nearest first: from the contour's pixels at its depth or
//     nearer, the 4-connected pixels at that depth or nearer that stand more than above_ground_m
//     over the local ground, in a window beside and below the contour (a rock's face reaches down
//     from its top edge to its foot; the ground in front of it is nearer but not above the
//     ground, the ground behind it farther). The local ground is the laser rock detector's
//     (local_ground.hpp) on every ground_stride_px-th pixel's point. A rock's pixels are not
//     given to a farther one.
//     A rock cut by the image border, or by the left border that the right camera does not see,
//     is kept with the size and centre of its part in view (counted as at_border).
//  5. The ellipse of those pixels (their second moments) and their median depth: the range.
//  6. Size: the height is the pixels' 95 % height h over the local ground; the diameter comes
//     from their horizontal extent less edge_fattening_px at that depth, divided by
//     sqrt(1 - (above_ground_m / h)²) (the width of an elliptical profile that high over the
//     ground; at most a factor of 1.5). Rejected outside
//     [min_diameter_m, max_diameter_m], [min_height_m, max_height_m], lower than
//     min_height_ratio x diameter (ridges and crater rims are wide and low), not reaching down to
//     the ground (a patch of wrong disparities floats: its lowest 5 % more than above_ground_m + a
//     quarter of its height up), or beyond max_range_m.
//  7. A rock whose ellipse centre lies inside a nearer rock's ellipse is a part of it and dropped.
//  8. Of candidates whose footprints overlap (centres closer than the sum of their radii),
//     the one with the most pixels stays: a bulging front face has an edge of its own below the
//     top edge, and one rock gives two candidates.
//  Output: class "rock", centre a fraction centre_depth_fraction of the radius behind the
//  visible surface at the ellipse centre and the median depth (a rock seen from a mast shows its
//  top as well as its front face), diameter, covariance from the disparity and column uncertainty
//  (stereo_detector.hpp), truth_id = the majority object id of the rock's pixels (0 if none;
//  scoring only).
//
// perception.stereo_rock_detector: the inputs and output of stereo_detector.hpp (class rock).

#include <cstdint>
#include <opencv2/core.hpp>

#include "vtb/core/geometry.hpp"
#include "vtb/perception/stereo_detector.hpp"
#include "vtb/sensors/landmarks.hpp"

namespace vtb::perception {

struct StereoRockDetectorOptions {
  int fill_block_px = 9;              ///< block whose maximum disparity an unknown pixel takes (odd)
  double edge_threshold = 0.03;       ///< relative disparity gradient [1/px] of a (strong) edge pixel
  double weak_edge_fraction = 0.4;    ///< weak edge pixels (this fraction of the threshold) continue contours
  double contour_tolerance = 0.1;     ///< relative foreground-disparity difference within one contour
  int min_contour_px = 12;            ///< fewest edge pixels of a rock's contour
  int min_rock_px = 20;               ///< fewest pixels of a rock
  int ground_stride_px = 2;           ///< every this many pixels give a point for the ground estimate
  double ground_cell_m = 0.5;         ///< local ground (local_ground.hpp), as the laser rock detector's
  double ground_radius_m = 2.0;
  std::int64_t ground_iterations = 3;
  double ground_quantile = 0.4;       ///< a ground cell's height: this quantile of its points' (noise)
  double above_ground_m = 0.15;       ///< a rock's pixels stand higher than this over the local ground
  double min_diameter_m = 0.3;
  double max_diameter_m = 4.0;
  double min_height_m = 0.2;
  double max_height_m = 3.0;
  double min_height_ratio = 0.15;     ///< least height / diameter (a ridge of the terrain is wide and low)
  double max_range_m = 15.0;          ///< farther rocks are not looked for (depth of the contour)
  double edge_fattening_px = 2.0;     ///< taken off the ellipse's width (edges and filled borders widen it)
  double centre_depth_fraction = 0.5; ///< the centre lies this fraction of the radius behind the median surface
  double disparity_sigma_px = 0.25;   ///< σ of a rock's median disparity
  double column_sigma_px = 3.0;       ///< σ of its centre column
  double min_sigma_m = 0.05;          ///< added in quadrature to the position σ
  /// Throws InputError naming the field.
  void validate() const;
};

struct StereoRockStats {
  std::uint64_t images = 0;
  std::uint64_t edge_pixels = 0;
  std::uint64_t contours = 0;          ///< with at least min_contour_px pixels, within range
  std::uint64_t too_few_pixels = 0;    ///< fewer than min_rock_px rock pixels
  std::uint64_t at_border = 0;         ///< detections cut by the image border or the border the right camera does not see
  std::uint64_t rejected_size = 0;
  std::uint64_t rejected_height = 0;
  std::uint64_t inside_nearer = 0;     ///< ellipse centre inside a nearer rock's ellipse
  std::uint64_t merged = 0;            ///< candidates overlapping a bigger one (one rock in two parts)
  std::uint64_t detections = 0;
};

/// One rock found in the image: its ellipse (pixels) with the landmark it gives.
struct StereoRock {
  cv::RotatedRect ellipse;
  LandmarkObservation landmark;
};

/// The rocks of one disparity image (CV_32F px, NaN = none) in base_link. `T_base_optical`: the
/// rectified left camera's optical frame in base_link. `object_ids` (CV_32S, optional): truth ids
/// of the same pixels. Never returns a landmark with a non-finite value. Rocks nearest first.
[[nodiscard]] std::vector<StereoRock> detect_stereo_rocks(const cv::Mat& disparity, const StereoGeometry& geometry,
                                                          const Isometry3& T_base_optical,
                                                          const StereoRockDetectorOptions& options,
                                                          const cv::Mat* object_ids = nullptr,
                                                          StereoRockStats* stats = nullptr);

class StereoRockDetector final : public StereoLandmarkDetector {
 public:
  explicit StereoRockDetector(const ComponentContext& ctx);
  void configure() override;
  [[nodiscard]] const StereoRockDetectorOptions& options() const { return options_; }

 private:
  [[nodiscard]] LandmarkObservations detect(const cv::Mat& disparity, const StereoGeometry& geometry,
                                            const Isometry3& T_base_optical, const cv::Mat* object_ids) override;
  [[nodiscard]] nlohmann::json detector_report() const override;

  StereoRockDetectorOptions options_;
  StereoRockStats stats_;
};

}  // namespace vtb::perception
