#pragma once
// perception.stereo_disparity: the disparity stage as a component. Inputs `left` and `right`
// (vtb.Image, mono8 or rgb8, both exposures of one instant: a pair is two samples with the same
// stamp; a sample without its partner is counted and dropped). The pair is rectified first
// (StereoRectifier) with the `calibration` file, or, without one, when the two images are in
// different frames: from their intrinsics and distortion (Image) and the pose of the right optical
// frame in the left one (the board's frame tree), as sim.stereo_camera declares them. Images of
// one frame without a calibration are taken as rectified. Outputs, in the left camera's frame and
// with the rectified intrinsics:
//   disparity  32FC1, px (NaN: no estimate)
//   valid      mono8, 255 where matched and consistent, 0 where filled or without an estimate
//   depth      32FC1, m along the optical axis (z = f B / d), when the baseline is known (from the
//              calibration, or baseline_m)
// The images also go as cv::Mat through process() (the `vtb stereo` command, tests, benches).

#include <opencv2/core.hpp>
#include <optional>

#include "vtb/board/component.hpp"
#include "vtb/perception/stereo_matcher.hpp"
#include "vtb/perception/stereo_rectifier.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

class StereoDisparity final : public Component {
 public:
  explicit StereoDisparity(const ComponentContext& ctx);
  void configure() override;
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

  struct Result {
    cv::Mat left;       ///< the (rectified) left image the disparity belongs to
    Disparity disparity;
    cv::Mat depth;      ///< CV_32F m, empty when the baseline is unknown
  };
  /// The stage on one pair (rectified first when there is a calibration). `fx_px` is the focal
  /// length of rectified input for depth from baseline_m (the calibration's is used when there is one).
  [[nodiscard]] Result process(const cv::Mat& left, const cv::Mat& right, double fx_px = 0.0) const;
  [[nodiscard]] const StereoMatcherOptions& options() const { return options_; }
  [[nodiscard]] const std::optional<StereoRectifier>& rectifier() const { return rectifier_; }
  /// The baseline used for depth [m]; 0 when unknown.
  [[nodiscard]] double baseline_m() const;

 private:
  void run(const Sample<Image>& left, const Sample<Image>& right);
  /// Builds the rectifier from the first pair's images and the frame tree (see above).
  void calibrate_from_frames(const Sample<Image>& left, const Sample<Image>& right);

  StereoMatcherOptions options_;
  Input<Image>& left_;
  Input<Image>& right_;
  Output<Image>& disparity_out_;
  Output<Image>& valid_out_;
  Output<Image>& depth_out_;
  Param<std::string>& calibration_;
  Param<double>& baseline_;
  Param<double>& alpha_;
  std::optional<StereoMatcher> matcher_;
  std::optional<StereoRectifier> rectifier_;
  bool frames_checked_ = false;
  std::optional<Sample<Image>> pending_left_, pending_right_;
  std::uint64_t pairs_ = 0;
  std::uint64_t unpaired_ = 0;
  double valid_fraction_sum_ = 0.0;
  double match_s_ = 0.0;
};

}  // namespace vtb::perception
