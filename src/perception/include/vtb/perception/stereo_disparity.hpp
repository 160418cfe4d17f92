#pragma once
// perception.stereo_disparity: the disparity stage as a component. Inputs `left` and `right`
// (vtb.Image, mono8 or rgb8), paired and rectified as StereoPairComponent does (same stamp;
// `calibration` file or the frame tree). Outputs, in the left camera's frame and with the
// rectified intrinsics:
//   disparity  32FC1, px (NaN: no estimate)
//   valid      mono8, 255 where matched and consistent, 0 where filled or without an estimate
//   depth      32FC1, m along the optical axis (z = f B / d), when the baseline is known (from the
//              calibration, or baseline_m)
// The images also go as cv::Mat through process() (the `vtb stereo` command, tests, benches).

#include <opencv2/core.hpp>
#include <optional>

#include "vtb/board/component.hpp"
#include "vtb/perception/stereo_matcher.hpp"
#include "vtb/perception/stereo_pair_input.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

class StereoDisparity final : public StereoPairComponent {
 public:
  explicit StereoDisparity(const ComponentContext& ctx);
  void configure() override;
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

 private:
  void on_pair(const Sample<Image>& left, const StereoRectifier::Pair& pair, const StereoGeometry& geometry) override;
  /// Disparity (and depth when f B > 0) of a rectified pair.
  [[nodiscard]] Result match(const StereoRectifier::Pair& pair, double fb_px_m) const;

  StereoMatcherOptions options_;
  Output<Image>& disparity_out_;
  Output<Image>& valid_out_;
  Output<Image>& depth_out_;
  std::optional<StereoMatcher> matcher_;
  double valid_fraction_sum_ = 0.0;
  double match_s_ = 0.0;
};

}  // namespace vtb::perception
