// Stereo calibration files: EuRoC's sensor.yaml pair (real data, when present) and OpenCV's
// stereo calibration YAML / XML.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "vtb/core/error.hpp"
#include "vtb/perception/stereo_calibration.hpp"

using namespace vtb;
using namespace vtb::perception;
namespace fs = std::filesystem;

namespace {

fs::path euroc_camera_dir(int k) {
  const char* dir = std::getenv("VTB_DATA_DIR");
  return dir ? fs::path(dir) / "euroc_v1_01_micro" / "mav0" / ("cam" + std::to_string(k)) : fs::path();
}

fs::path write_text(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("vtb_stereo_calibration_test_" + name);
  std::ofstream(p) << text;
  return p;
}

std::string error_of(const auto& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no InputError";
}

// As OpenCV's stereo_calib sample writes intrinsics and extrinsics (merged into one file), with
// 8 distortion coefficients of which the last three are 0.
const char* kOpenCvYaml = R"(%YAML:1.0
---
image_width: 640
image_height: 480
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500.5, 0., 320.25, 0., 501.75, 240.5, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 8
   dt: d
   data: [ -0.25, 0.08, 0.001, -0.002, 0.01, 0., 0., 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 499.5, 0., 318.75, 0., 500.25, 241.5, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.24, 0.07, 0.0005, 0.001, 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -0.12, 0., 0. ]
)";

}  // namespace

// The EuRoC rig (V1_01 excerpt): the values of cam0/sensor.yaml, and the right camera 0.110 m to
// the right of the left one with axes within 1 degree (the published baseline is 0.110 m).
TEST(StereoCalibration, ReadsTheEurocPair) {
  const fs::path left = euroc_camera_dir(0), right = euroc_camera_dir(1);
  if (left.empty() || !fs::exists(left / "sensor.yaml") || !fs::exists(right / "sensor.yaml"))
    GTEST_SKIP() << "EuRoC excerpt not found (VTB_DATA_DIR/euroc_v1_01_micro)";
  const StereoCalibration c = read_euroc_stereo(left / "sensor.yaml", right / "sensor.yaml");
  EXPECT_EQ(c.left.width, 752U);
  EXPECT_EQ(c.left.height, 480U);
  EXPECT_DOUBLE_EQ(c.left.fx, 458.654);
  EXPECT_DOUBLE_EQ(c.left.fy, 457.296);
  EXPECT_DOUBLE_EQ(c.left.cx, 367.215);
  EXPECT_DOUBLE_EQ(c.left.cy, 248.375);
  EXPECT_DOUBLE_EQ(c.left.distortion[0], -0.28340811);
  EXPECT_DOUBLE_EQ(c.left.distortion[4], 0.0);
  EXPECT_DOUBLE_EQ(c.right.fx, 457.587);
  EXPECT_NEAR(c.baseline_m(), 0.1101, 0.0005);
  EXPECT_GT(c.T_left_right.translation().x(), 0.109);  // to the right (optical x)
  EXPECT_LT(std::abs(c.T_left_right.translation().y()), 0.005);
  EXPECT_LT(std::abs(c.T_left_right.translation().z()), 0.005);
  const double angle = Eigen::AngleAxisd(c.T_left_right.linear()).angle();
  EXPECT_LT(angle, 0.02);  // 0.8 degrees
  EXPECT_GT(angle, 0.005);
}

// OpenCV's file: the values as written; the pose of the right camera is the inverse of (R, T).
TEST(StereoCalibration, ReadsOpenCvStereoYaml) {
  const StereoCalibration c = read_opencv_stereo(write_text("read.yml", kOpenCvYaml));
  EXPECT_EQ(c.left.width, 640U);
  EXPECT_EQ(c.right.height, 480U);
  EXPECT_DOUBLE_EQ(c.left.fx, 500.5);
  EXPECT_DOUBLE_EQ(c.left.cy, 240.5);
  EXPECT_DOUBLE_EQ(c.left.distortion[4], 0.01);
  EXPECT_DOUBLE_EQ(c.right.cx, 318.75);
  EXPECT_DOUBLE_EQ(c.right.distortion[3], 0.001);
  EXPECT_DOUBLE_EQ(c.baseline_m(), 0.12);
  EXPECT_DOUBLE_EQ(c.T_left_right.translation().x(), 0.12);  // x_right = x_left - 0.12: the right camera at +0.12
}

// Written and read back, as YAML and as XML: the same calibration to the last bit or nearly
// (1e-12 relative).
TEST(StereoCalibration, OpenCvFilesRoundTrip) {
  StereoCalibration c;
  c.left = PinholeCamera{752, 480, 458.654, 457.296, 367.215, 248.375, {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, 0.0}};
  c.right = PinholeCamera{752, 480, 457.587, 456.134, 379.999, 255.238, {-0.28368365, 0.07451284, -0.00010473, -3.5559e-05, 0.001}};
  c.T_left_right = Eigen::Translation3d(0.110, -0.0004, 0.0009) * Eigen::AngleAxisd(0.0032, Vec3(0.3, 0.9, 0.1).normalized());
  for (const char* name : {"round.yml", "round.xml"}) {
    const fs::path p = fs::temp_directory_path() / (std::string("vtb_stereo_calibration_test_") + name);
    write_opencv_stereo(c, p);
    const StereoCalibration r = read_opencv_stereo(p);
    SCOPED_TRACE(name);
    EXPECT_EQ(r.left.width, 752U);
    EXPECT_NEAR(r.left.fx, c.left.fx, 1e-12 * c.left.fx);
    EXPECT_NEAR(r.right.cy, c.right.cy, 1e-12 * c.right.cy);
    for (std::size_t i = 0; i < 5; ++i) EXPECT_NEAR(r.right.distortion[i], c.right.distortion[i], 1e-15) << i;
    EXPECT_LT((r.T_left_right.matrix() - c.T_left_right.matrix()).norm(), 1e-12);
  }
}

// Bad files name the file and the key: a missing key, a wrong model, a matrix of the wrong shape,
// a rotation that is not one, distortion terms that are not read, no file.
TEST(StereoCalibration, BadFilesAreInputErrorsNamingFileAndKey) {
  std::string yaml = kOpenCvYaml;
  const auto without = [](std::string text, const std::string& key) {  // the key's line, or its matrix
    const auto b = text.find("\n" + key + ":") + 1;
    const auto line_end = text.find("\n", b);
    const bool matrix = text.compare(line_end - 15, 15, "!!opencv-matrix") == 0;
    const auto e = matrix ? text.find("\n", text.find("data:", b)) : line_end;
    return text.erase(b, e - b + 1);
  };
  const fs::path no_m2 = write_text("no_m2.yml", without(yaml, "M2"));
  const std::string e1 = error_of([&] { (void)read_opencv_stereo(no_m2); });
  EXPECT_NE(e1.find(no_m2.string()), std::string::npos) << e1;
  EXPECT_NE(e1.find("'M2' is missing"), std::string::npos) << e1;
  std::string bad_r = yaml;
  bad_r.replace(bad_r.find("data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]"), 44, "data: [ 2., 0., 0., 0., 1., 0., 0., 0., 1. ]");
  EXPECT_NE(error_of([&] { (void)read_opencv_stereo(write_text("bad_r.yml", bad_r)); }).find("'R' is not a rotation"),
            std::string::npos);
  std::string thin_prism = yaml;
  thin_prism.replace(thin_prism.find("0.01, 0., 0., 0. ]"), 18, "0.01, 0., 0., 0.5 ]");
  EXPECT_NE(error_of([&] { (void)read_opencv_stereo(write_text("prism.yml", thin_prism)); }).find("'D1' coefficient 8"),
            std::string::npos);
  EXPECT_NE(error_of([&] { (void)read_opencv_stereo(write_text("no_size.yml", without(without(yaml, "image_width"), "image_height"))); })
                .find("image_width"),
            std::string::npos);
  EXPECT_NE(error_of([&] { (void)read_opencv_stereo(write_text("junk.yml", "{ not: [ closed")); }).find("junk.yml"),
            std::string::npos);
  std::string four_t = yaml;
  four_t.replace(four_t.find("rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.12, 0., 0. ]"), 54,
                 "rows: 4\n   cols: 1\n   dt: d\n   data: [ -0.12, 0., 0., 1. ]");
  EXPECT_NE(error_of([&] { (void)read_opencv_stereo(write_text("four_t.yml", four_t)); }).find("'T' has 4 numbers"),
            std::string::npos);
  EXPECT_THROW((void)read_opencv_stereo("/nonexistent/stereo.yml"), InputError);
  const std::string fisheye = "%YAML:1.0\ncamera_model: pinhole\ndistortion_model: equidistant\nintrinsics: [1, 1, 1, 1]\n"
                              "resolution: [10, 10]\ndistortion_coefficients: [0, 0, 0, 0]\n"
                              "T_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n";
  const fs::path f = write_text("fisheye.yaml", fisheye);
  const std::string e2 = error_of([&] { (void)read_euroc_stereo(f, f); });
  EXPECT_NE(e2.find("'distortion_model' is 'equidistant'"), std::string::npos) << e2;
  EXPECT_NE(e2.find("fisheye.yaml"), std::string::npos) << e2;
  std::string short_t = fisheye;
  short_t.replace(short_t.find("equidistant"), 11, "radial-tangential");
  short_t.replace(short_t.find("0, 0, 0, 1]"), 11, "0, 0, 1]");
  EXPECT_NE(error_of([&] { (void)read_euroc_stereo(write_text("short.yaml", short_t), f); }).find("'T_BS' has 15 data values"),
            std::string::npos);
}
