#pragma once
// Tree trunks from a disparity image, as the method describes: regions of nearly constant
// disparity, their bounding boxes; a region is a trunk when it is tall and narrow (its
// median row width over its height below max_aspect). A trunk's column gives the bearing, its
// median disparity the range to its surface, its width the diameter (the silhouette of a
// cylinder of radius r at distance D spans 2 r / D radians); the centre lies a radius behind the
// surface. Covariance from the disparity and column uncertainty: σ_range = z² σ_d / (f B),
// σ_bearing = σ_u / f. "Constant" is taken in the quantity a vertical trunk keeps along its
// height whatever the camera's pitch: each pixel's distance ahead of the camera along the
// horizontal projection of its optical axis (the depth itself for a level camera); a region grows
// while a pixel's distance is within region_tolerance (relative) of the region's seed pixel. The
// ground's distance grows from row to row, so its regions are bands; those, like stones, span
// less than min_height_m in height. A wall facing the camera is one wide region. A trunk cut into
// pieces (a branch in front, a band without estimates) gives candidates close together: of those
// nearer than merge_distance_m to each other only the one with the most pixels is kept.
//
// perception.stereo_tree_detector: the inputs and output of stereo_detector.hpp (output class
// tree).

#include <opencv2/core.hpp>
#include <optional>

#include "vtb/core/geometry.hpp"
#include "vtb/perception/stereo_detector.hpp"
#include "vtb/sensors/landmarks.hpp"

namespace vtb::perception {

struct StereoTreeDetectorOptions {
  double region_tolerance = 0.05;   ///< relative difference of the distance ahead to the region's seed that still joins
  int min_height_px = 20;           ///< shortest trunk region in the image
  double min_height_m = 1.0;        ///< least height a trunk region spans in the world
  int min_width_px = 3;             ///< narrowest trunk region (median row width)
  double max_aspect = 0.4;          ///< largest median width / height of a trunk region
  double min_diameter_m = 0.08;
  double max_diameter_m = 1.5;
  double max_range_m = 25.0;        ///< farther regions are ignored
  double edge_fattening_px = 3.0;   ///< taken off a region's width (block matching widens silhouettes)
  double merge_distance_m = 1.0;    ///< of candidates closer than this, the one with the most pixels stays
  double disparity_sigma_px = 0.25; ///< σ of a median disparity
  double column_sigma_px = 3.0;     ///< σ of the trunk's centre column (its silhouette edges move by about a block)
  double min_sigma_m = 0.02;        ///< added in quadrature to the position σ
  /// Throws InputError naming the field.
  void validate() const;
};

struct StereoTreeStats {
  std::uint64_t images = 0;
  std::uint64_t regions = 0;      ///< regions of at least min_height_px x min_width_px pixels
  std::uint64_t rejected_shape = 0;
  std::uint64_t rejected_size = 0;
  std::uint64_t merged = 0;       ///< candidates dropped for a bigger one nearby (one trunk in pieces)
  std::uint64_t detections = 0;
};

/// The trunks of one disparity image (CV_32F px, NaN = none) in base_link. `T_base_optical`: the
/// rectified left camera's optical frame in base_link. `object_ids` (CV_32S, optional): truth ids
/// of the same pixels. Never returns a landmark with a non-finite value.
[[nodiscard]] LandmarkObservations detect_stereo_trees(const cv::Mat& disparity, const StereoGeometry& geometry,
                                                       const Isometry3& T_base_optical,
                                                       const StereoTreeDetectorOptions& options,
                                                       const cv::Mat* object_ids = nullptr,
                                                       StereoTreeStats* stats = nullptr);

class StereoTreeDetector final : public StereoLandmarkDetector {
 public:
  explicit StereoTreeDetector(const ComponentContext& ctx);
  void configure() override;
  [[nodiscard]] const StereoTreeDetectorOptions& options() const { return options_; }

 private:
  [[nodiscard]] LandmarkObservations detect(const cv::Mat& disparity, const StereoGeometry& geometry,
                                            const Isometry3& T_base_optical, const cv::Mat* object_ids) override;
  [[nodiscard]] nlohmann::json detector_report() const override;

  StereoTreeDetectorOptions options_;
  StereoTreeStats stats_;
};

}  // namespace vtb::perception
