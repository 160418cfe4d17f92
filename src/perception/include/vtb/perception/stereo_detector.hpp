#pragma once
// The component frame shared by the stereo landmark detectors (perception.stereo_tree_detector,
// perception.stereo_rock_detector): inputs `disparity` (32FC1 px, rectified, NaN = none; the
// trigger), `depth` (32FC1 m of the same stamp: f B = z d, so there is no baseline parameter),
// optional `valid` (the disparity stage's mask: pixels it filled are no measurement and are taken
// as unknown) and `object_id` (32SC1 truth of the same stamp, for the truth ids that detection
// scoring uses); one output `landmarks` (base_link) with one local landmark map per disparity
// image. The camera's optical frame comes from the frame tree by the images' frame
// ("<frame>_optical"); the rectification rotation is taken as the identity (exact for
// sim.stereo_camera's parallel rig). A derived detector binds its parameters to its Options
// struct, validates them in configure() through configure_detector() and detects in detect().

#include <opencv2/core.hpp>
#include <opencv2/core/types.hpp>
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "vtb/board/component.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/perception/detector_options.hpp"
#include "vtb/perception/stereo_geometry.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

/// Uncertainties of a landmark seen at one pixel: σ_range = z² σ_d / (f B) (z the depth),
/// σ_bearing = σ_u / f, each with min_sigma_m added in quadrature.
struct StereoSigmas {
  double disparity_px = 0.25;
  double column_px = 3.0;
  double min_m = 0.02;
};

/// The observation (range, bearing in base_link, with covariance) of a round landmark of `radius_m`
/// whose visible surface is seen at pixel (u, v) of the rectified left camera at depth z_m: its
/// centre lies a radius behind that surface point, horizontally along the line of sight. Returns
/// nothing if the position or covariance is not finite.
[[nodiscard]] std::optional<LandmarkObservation> observe_behind_surface(const std::string& landmark_class, double u_px,
                                                                        double v_px, double z_m, double radius_m,
                                                                        const StereoGeometry& g,
                                                                        const Isometry3& T_base_optical,
                                                                        const StereoSigmas& sigmas);

/// Draws landmarks of one disparity image on a BGR picture of the rectified left camera, for
/// people: landmark i with an outline (outlines[i], rock ellipses) as that outline in orange, one
/// without (trees) as a green band of its width at its column; each labelled with its diameter.
/// Lines grow with the picture (2 px up to 640 px wide), so they stay visible when it is scaled.
void draw_stereo_detections(cv::Mat& bgr, const std::vector<LandmarkObservation>& landmarks,
                            const std::vector<cv::RotatedRect>& outlines, const StereoGeometry& geometry,
                            const Isometry3& T_base_optical);

/// The median of `v` (the upper one of an even count), reordering it. `v` must not be empty.
template <class T>
[[nodiscard]] T median_in_place(std::vector<T>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

/// The diameter of a round object whose silhouette is w px wide at surface depth z: a circle of
/// radius r at axis distance z + r spans w = 2 f r / (z + r) px.
[[nodiscard]] double diameter_from_silhouette(double width_px, double z_m, double fx_px);

class StereoLandmarkDetector : public Component {
 public:
  /// Pairs each disparity image with the depth (and valid, object_id) of its stamp and publishes
  /// detect()'s landmarks with its stamp; without a depth image of its stamp it publishes none.
  void react(TimeNs now) final;
  [[nodiscard]] nlohmann::json report() const override;
  /// The image outlines (ellipses, pixels) of the landmarks of the last disparity image, in the
  /// order of its landmarks, for views; empty for a detector that has none (trees).
  [[nodiscard]] const std::vector<cv::RotatedRect>& last_outlines() const { return outlines_; }

 protected:
  StereoLandmarkDetector(const ComponentContext& ctx, const std::string& landmarks_doc);

  /// Checks `options` (its validate() throws InputError naming the field), with this component's
  /// name and type in the message.
  template <class Options>
  void configure_detector(const Options& options) {
    check_detector_options(*this, options);
  }

  /// The landmarks of one disparity image (CV_32F px, NaN = none) in base_link; `object_ids`
  /// (CV_32S, the same size) when the truth is connected.
  [[nodiscard]] virtual LandmarkObservations detect(const cv::Mat& disparity, const StereoGeometry& geometry,
                                                    const Isometry3& T_base_optical, const cv::Mat* object_ids) = 0;
  /// The detector's own counters, merged into report().
  [[nodiscard]] virtual nlohmann::json detector_report() const = 0;
  /// detect() sets the outlines of its landmarks here (or leaves them empty).
  std::vector<cv::RotatedRect> outlines_;

 private:
  Input<Image>& disparity_;
  Input<Image>& depth_;
  Input<Image>& valid_;
  Input<Image>& object_id_;
  Output<LandmarkObservations>& landmarks_;
  std::uint64_t without_depth_ = 0;
};

}  // namespace vtb::perception
