#include "vtb/perception/stereo_rectifier.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "vtb/core/error.hpp"

namespace vtb::perception {
StereoRectifier::StereoRectifier(const StereoCalibration& c, double alpha) {
  if (!(alpha >= 0.0 && alpha <= 1.0)) throw InputError(fmt::format("stereo rectification: alpha = {} (must be in [0, 1])", alpha));
  if (c.left.width != c.right.width || c.left.height != c.right.height || c.left.width == 0 || c.left.height == 0)
    throw InputError(fmt::format("stereo rectification: the cameras' images are {}x{} and {}x{} (must be one size)",
                                 c.left.width, c.left.height, c.right.width, c.right.height));
  if (!(c.baseline_m() > 0.0)) throw InputError("stereo rectification: the calibration has no baseline");
  size_ = cv::Size(static_cast<int>(c.left.width), static_cast<int>(c.left.height));
  const OpenCvStereo o = to_opencv(c);
  cv::stereoRectify(o.K1, o.D1, o.K2, o.D2, size_, o.R, o.T, R1_, R2_, P1_, P2_, Q_, cv::CALIB_ZERO_DISPARITY, alpha, size_);
  cv::initUndistortRectifyMap(o.K1, o.D1, R1_, P1_, size_, CV_32FC1, map_left_x_, map_left_y_);
  cv::initUndistortRectifyMap(o.K2, o.D2, R2_, P2_, size_, CV_32FC1, map_right_x_, map_right_y_);
  // P2 = [f 0 cx f*Tx'; ...] with Tx' = -baseline along the rectified x axis.
  baseline_m_ = -P2_.at<double>(0, 3) / P2_.at<double>(0, 0);
}

StereoRectifier::Pair StereoRectifier::rectify(const cv::Mat& left, const cv::Mat& right) const {
  if (left.size() != size_ || right.size() != size_)
    throw InputError(fmt::format("stereo rectification: images of {}x{} and {}x{} for a calibration of {}x{}", left.cols,
                                 left.rows, right.cols, right.rows, size_.width, size_.height));
  Pair p;
  cv::remap(left, p.left, map_left_x_, map_left_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, p.right, map_right_x_, map_right_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return p;
}

double StereoRectifier::depth_m(double disparity_px) const {
  return disparity_px > 0.0 ? focal_px() * baseline_m_ / disparity_px : std::numeric_limits<double>::infinity();
}

}  // namespace vtb::perception
