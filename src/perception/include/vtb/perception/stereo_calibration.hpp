#pragma once
// Stereo calibration of a real or simulated rig: two pinhole cameras with radial-tangential
// distortion and the pose of the right camera in the left one's optical frame (x right, y down,
// z forward). Read from
//
//   EuRoC       two sensor.yaml files (mav0/cam0, mav0/cam1): intrinsics [fu, fv, cu, cv],
//               distortion_coefficients [k1, k2, p1, p2] (radial-tangential), resolution
//               [width, height] and T_BS, the camera's pose in the body frame (4 x 4, row-major);
//   OpenCV      the YAML or XML file of cv::FileStorage that stereo calibration tools write:
//               M1, D1, M2, D2 (3 x 3 camera matrices, 4/5/8... distortion coefficients: the first
//               five are used, the rest must be zero), R and T with x_right = R x_left + T, and
//               the image size as `image_width` / `image_height` or `image_size` [w, h]
//               (or `width` / `height`).
//
// Both go through cv::FileStorage (EuRoC's files are OpenCV's YAML 1.0 dialect). Errors are
// vtb::InputError naming the file and the key.

#include <array>
#include <cstdint>
#include <filesystem>

#include <opencv2/core.hpp>

#include "vtb/core/geometry.hpp"

namespace vtb::perception {

/// A pinhole camera with radial-tangential ("plumb_bob") distortion.
struct PinholeCamera {
  std::uint32_t width = 0, height = 0;  ///< [px]
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< [px]
  std::array<double, 5> distortion{};  ///< k1, k2, p1, p2, k3
};

struct StereoCalibration {
  PinholeCamera left, right;
  /// The right camera's pose in the left camera's optical frame (x_left = T_left_right x_right).
  Isometry3 T_left_right = Isometry3::Identity();
  [[nodiscard]] double baseline_m() const { return T_left_right.translation().norm(); }
};

/// The calibration in OpenCV's terms (as stereoRectify takes it and the stereo file holds it):
/// camera matrices K, distortion rows D (k1, k2, p1, p2, k3), and R, T with x_right = R x_left + T.
struct OpenCvStereo {
  cv::Mat K1, D1, K2, D2, R, T;
};
[[nodiscard]] OpenCvStereo to_opencv(const StereoCalibration& calibration);

/// EuRoC: the left and right cameras' sensor.yaml. Throws InputError (file, key) for a missing
/// file, a key that is absent or malformed, or a model other than pinhole / radial-tangential.
[[nodiscard]] StereoCalibration read_euroc_stereo(const std::filesystem::path& left_yaml,
                                                  const std::filesystem::path& right_yaml);

/// OpenCV's stereo calibration file (.yml, .yaml or .xml). Throws InputError (file, key).
[[nodiscard]] StereoCalibration read_opencv_stereo(const std::filesystem::path& file);

/// Either: a folder holding cam0/sensor.yaml and cam1/sensor.yaml (EuRoC's mav0, left = cam0),
/// or an OpenCV stereo file. Throws InputError as those readers do, or for a folder without them.
[[nodiscard]] StereoCalibration read_stereo_calibration(const std::filesystem::path& path);

/// Writes `calibration` as read_opencv_stereo reads it (YAML or XML by the extension). Throws
/// vtb::RuntimeError if the file cannot be written.
void write_opencv_stereo(const StereoCalibration& calibration, const std::filesystem::path& file);

}  // namespace vtb::perception
