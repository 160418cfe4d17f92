#pragma once
// StereoRectifier: undistorts and rectifies a calibrated pair so that a point's two images lie on
// the same row (OpenCV stereoRectify for the rectifying rotations and projections,
// initUndistortRectifyMap for the per-pixel maps, computed once in the constructor; remap with
// bilinear interpolation per pair). The rectified cameras share one focal length f and principal
// row; a disparity d = x_left - x_right > 0 is at depth z = f * baseline / d.

#include <opencv2/core.hpp>

#include "vtb/perception/stereo_calibration.hpp"

namespace vtb::perception {

class StereoRectifier {
 public:
  /// `alpha` as stereoRectify's: 0 = only valid pixels in the rectified images, 1 = all source
  /// pixels kept (black borders); in [0, 1]. Throws InputError for a bad alpha or calibration
  /// (cameras of different image sizes).
  explicit StereoRectifier(const StereoCalibration& calibration, double alpha = 0.0);

  struct Pair {
    cv::Mat left, right;
  };
  /// The rectified images, of the calibration's size and the input's type. Throws InputError
  /// for images of another size than the calibration's.
  [[nodiscard]] Pair rectify(const cv::Mat& left, const cv::Mat& right) const;

  /// The rectified pinhole: focal length [px], principal point [px], baseline [m].
  [[nodiscard]] double focal_px() const { return P1_.at<double>(0, 0); }
  [[nodiscard]] double cx_px() const { return P1_.at<double>(0, 2); }
  [[nodiscard]] double cy_px() const { return P1_.at<double>(1, 2); }
  [[nodiscard]] double baseline_m() const { return baseline_m_; }
  /// Depth of a disparity [m] (infinite for d <= 0).
  [[nodiscard]] double depth_m(double disparity_px) const;

  /// stereoRectify's outputs, for callers that reproject (Q: disparity -> 3D).
  [[nodiscard]] const cv::Mat& R1() const { return R1_; }
  [[nodiscard]] const cv::Mat& R2() const { return R2_; }
  [[nodiscard]] const cv::Mat& P1() const { return P1_; }
  [[nodiscard]] const cv::Mat& P2() const { return P2_; }
  [[nodiscard]] const cv::Mat& Q() const { return Q_; }

 private:
  cv::Size size_;
  cv::Mat R1_, R2_, P1_, P2_, Q_;
  cv::Mat map_left_x_, map_left_y_, map_right_x_, map_right_y_;
  double baseline_m_ = 0.0;
};

}  // namespace vtb::perception
