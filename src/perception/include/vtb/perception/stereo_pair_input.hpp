#pragma once
// The stereo pair as the stereo components take it in (perception.stereo_disparity,
// perception.stereo_vo): inputs `left` and `right` (vtb.Image, both exposures of one instant: a pair
// is two samples with the same stamp; a sample without its partner is counted and dropped),
// rectified first (StereoRectifier) with the `calibration` file, or, without one, when the two
// images are in different frames: from their intrinsics and distortion (Image) and the pose of
// the right optical frame in the left one (the board's frame tree), as sim.stereo_camera declares
// them. Images of one frame without a calibration are taken as rectified (then `baseline_m`
// gives the baseline).

#include <opencv2/core.hpp>
#include <optional>

#include "vtb/board/component.hpp"
#include "vtb/perception/stereo_geometry.hpp"
#include "vtb/perception/stereo_rectifier.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::perception {

class StereoPairComponent : public Component {
 public:
  void configure() override;
  void react(TimeNs now) override;

  [[nodiscard]] const std::optional<StereoRectifier>& rectifier() const { return rectifier_; }
  /// The baseline [m]: the calibration's, or baseline_m; 0 when unknown.
  [[nodiscard]] double baseline_m() const;
  /// The pair rectified (or as it is, when there is nothing to rectify with).
  [[nodiscard]] StereoRectifier::Pair rectify(const cv::Mat& left, const cv::Mat& right) const;

 protected:
  explicit StereoPairComponent(const ComponentContext& ctx);
  /// One pair (same stamp, size and encoding), rectified; `geometry` is the rectified left
  /// camera's (fb_px_m 0 when the baseline is unknown).
  virtual void on_pair(const Sample<Image>& left, const StereoRectifier::Pair& pair, const StereoGeometry& geometry) = 0;
  [[nodiscard]] std::uint64_t pairs() const { return pairs_; }
  [[nodiscard]] std::uint64_t unpaired() const { return unpaired_; }

  Input<Image>& left_;
  Input<Image>& right_;

 private:
  /// Builds the rectifier from the first pair's images and the frame tree (see above).
  void calibrate_from_frames(const Sample<Image>& left, const Sample<Image>& right);
  void run(const Sample<Image>& left, const Sample<Image>& right);

  Param<std::string>& calibration_;
  Param<double>& baseline_;
  Param<double>& alpha_;
  std::optional<StereoRectifier> rectifier_;
  bool frames_checked_ = false;
  std::optional<Sample<Image>> pending_left_, pending_right_;
  std::uint64_t pairs_ = 0;
  std::uint64_t unpaired_ = 0;
};

}  // namespace vtb::perception
