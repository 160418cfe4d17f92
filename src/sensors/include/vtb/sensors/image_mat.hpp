#pragma once
// vtb.Image <-> cv::Mat, header-only: for the modules that process images with OpenCV (error
// models, perception, recording); the sensors library itself does not link OpenCV, its users do.

#include <cstring>
#include <opencv2/core.hpp>
#include <string>

#include "vtb/core/error.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb {

/// The OpenCV type of an image encoding: mono8 CV_8UC1, rgb8 CV_8UC3 (in RGB order), 32FC1
/// CV_32FC1, 32SC1 CV_32SC1; -1 for an unknown one.
[[nodiscard]] inline int opencv_type(const std::string& encoding) {
  if (encoding == "mono8") return CV_8UC1;
  if (encoding == "rgb8") return CV_8UC3;
  if (encoding == "32FC1") return CV_32FC1;
  if (encoding == "32SC1") return CV_32SC1;
  return -1;
}

/// An image as a cv::Mat sharing its pixels (read only: do not write through it). Throws
/// InputError for an inconsistent image or one not of `accepted` encodings ("mono8 rgb8" etc.,
/// empty: any known).
[[nodiscard]] inline cv::Mat image_view(const Image& image, const std::string& accepted = "mono8 rgb8") {
  image.validate();
  const int type = opencv_type(image.encoding);
  if (type < 0 || (!accepted.empty() && (" " + accepted + " ").find(" " + image.encoding + " ") == std::string::npos)) {
    throw InputError("an image of encoding '" + image.encoding + "' where " + accepted + " is needed");
  }
  // cv::Mat wraps foreign memory through a non-const pointer; the view is only read.
  return {static_cast<int>(image.height), static_cast<int>(image.width), type,
          const_cast<std::uint8_t*>(image.data.data()), static_cast<std::size_t>(image.step)};
}

/// A cv::Mat (CV_8UC1, CV_8UC3, CV_32FC1, CV_32SC1) as an Image with the given intrinsics, the
/// pixels copied.
[[nodiscard]] inline Image to_image(const cv::Mat& mat, double fx_px, double fy_px, double cx_px, double cy_px) {
  std::string encoding;
  switch (mat.type()) {
    case CV_8UC1: encoding = "mono8"; break;
    case CV_8UC3: encoding = "rgb8"; break;
    case CV_32FC1: encoding = "32FC1"; break;
    case CV_32SC1: encoding = "32SC1"; break;
    default: throw InputError("no image encoding for an OpenCV matrix of type " + std::to_string(mat.type()));
  }
  Image image = Image::make(static_cast<std::uint32_t>(mat.cols), static_cast<std::uint32_t>(mat.rows), encoding);
  image.fx_px = fx_px;
  image.fy_px = fy_px;
  image.cx_px = cx_px;
  image.cy_px = cy_px;
  const std::size_t row_bytes = static_cast<std::size_t>(mat.cols) * mat.elemSize();
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(image.data.data() + static_cast<std::size_t>(y) * image.step, mat.ptr(y), row_bytes);
  }
  return image;
}

/// The same image (intrinsics, distortion) with new pixels of the same size and encoding.
[[nodiscard]] inline Image with_pixels(const Image& like, const cv::Mat& mat) {
  Image out = to_image(mat, like.fx_px, like.fy_px, like.cx_px, like.cy_px);
  out.distortion = like.distortion;
  return out;
}

}  // namespace vtb
