// Stereo visual odometry on real pairs: the KITTI odometry excerpt (51 rectified pairs of
// sequence 06, 60 m, ground-truth poses) and the EuRoC V1_01 excerpt (a still camera), both from
// $VTB_DATA_DIR (skipped without them); and bad input (black, duplicated and mismatched frames).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "vtb/core/error.hpp"
#include "vtb/experiment/odometry_drift.hpp"
#include "vtb/perception/stereo_calibration.hpp"
#include "vtb/perception/stereo_rectifier.hpp"
#include "vtb/perception/stereo_vo.hpp"

using namespace vtb;
using namespace vtb::perception;
namespace fs = std::filesystem;

namespace {

fs::path data(const char* name) {
  const char* dir = std::getenv("VTB_DATA_DIR");
  return dir ? fs::path(dir) / name : fs::path();
}

std::vector<Isometry3> kitti_poses(const fs::path& file) {
  std::vector<Isometry3> poses;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    Eigen::Matrix<double, 3, 4> m;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) s >> m(r, c);
    }
    Isometry3 T = Isometry3::Identity();
    T.linear() = m.leftCols<3>();
    T.translation() = m.col(3);
    poses.push_back(T);
  }
  return poses;
}

}  // namespace

// KITTI 06, frames 0-50 (60 m, nearly straight). Measured: see docs/visual-odometry.md.
TEST(StereoVo, KittiExcerptDriftsLessThanTwoPercent) {
  const fs::path dir = data("kitti_odom06_stereo51");
  if (dir.empty() || !fs::exists(dir / "poses.txt")) GTEST_SKIP() << "KITTI excerpt not found (VTB_DATA_DIR/kitti_odom06_stereo51)";
  // calib.txt: P0 and P1 (3 x 4, row-major), the rectified pair.
  std::ifstream calib(dir / "calib.txt");
  std::array<std::array<double, 12>, 2> P{};
  for (auto& row : P) {
    for (double& x : row) calib >> x;
  }
  const StereoGeometry rig{P[0][0], P[0][2], P[0][6], -P[1][3]};  // f B = -P1[0][3]
  EXPECT_NEAR(rig.fb_px_m / rig.fx_px, 0.5372, 1e-4);
  const std::vector<Isometry3> truth = kitti_poses(dir / "poses.txt");
  ASSERT_EQ(truth.size(), 51U);
  StereoVo vo(StereoVoOptions{}, rig);
  std::vector<Isometry3> estimate{Isometry3::Identity()};
  int keyframes = 0;
  for (int k = 0; k < 51; ++k) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", k);
    const cv::Mat left = cv::imread((dir / "image_0" / name).string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread((dir / "image_1" / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(left.empty()) << name;
    const StereoVoResult r = vo.process(left, right);
    if (k == 0) {
      EXPECT_EQ(r.status, StereoVoResult::Status::kStarted);
      EXPECT_GT(r.features, 200);
      continue;
    }
    ASSERT_EQ(r.status, StereoVoResult::Status::kTracking) << "frame " << k;
    EXPECT_GE(r.inliers, 50) << "frame " << k;
    EXPECT_LT(r.reprojection_rms_px, 0.7) << "frame " << k;  // the 1-px RANSAC threshold bounds it
    keyframes += r.keyframe ? 1 : 0;
    estimate.push_back(estimate.back() * r.T_prev_curr);
    // The increment's own error within 4 sigma of its covariance (translation).
    const Vec3 error = ((truth[static_cast<std::size_t>(k - 1)].inverse() * truth[static_cast<std::size_t>(k)]).inverse() *
                        r.T_prev_curr).translation();
    const double sigma = std::sqrt(r.covariance.topLeftCorner<3, 3>().trace());
    EXPECT_LT(error.norm(), 4.0 * sigma + 0.02) << "frame " << k;
  }
  const experiment::OdometryDrift d = experiment::odometry_drift(estimate, truth, {10.0, 20.0, 30.0, 40.0, 50.0});
  const double end_error = (estimate.back().translation() - truth.back().translation()).norm();
  std::printf("KITTI 06 0-50: translation drift %.3f %%, rotation %.5f deg/m over %zu segments; end point %.3f m of %.1f m; "
              "per-frame RPE %.3f m / %.4f deg; %d keyframes\n",
              d.translation_pct, d.rotation_deg_per_m, d.segments, end_error, truth.back().translation().norm(),
              d.rpe_translation_rmse_m, d.rpe_rotation_rmse_deg, keyframes);
  EXPECT_LT(d.translation_pct, 2.0);
  EXPECT_LT(d.rotation_deg_per_m, 0.02);
  EXPECT_GT(keyframes, 2) << "60 m of driving needs new keyframes";
}

// EuRoC V1_01, 30 frames of the MAV standing on the ground (1.5 s): the camera does not move.
TEST(StereoVo, EurocStillCameraStaysStill) {
  const fs::path mav0 = data("euroc_v1_01_micro") / "mav0";
  if (!fs::exists(mav0 / "cam0" / "sensor.yaml")) GTEST_SKIP() << "EuRoC excerpt not found (VTB_DATA_DIR/euroc_v1_01_micro)";
  const StereoCalibration c = read_euroc_stereo(mav0 / "cam0" / "sensor.yaml", mav0 / "cam1" / "sensor.yaml");
  const StereoRectifier rectifier(c);
  StereoVo vo(StereoVoOptions{}, StereoGeometry{rectifier.focal_px(), rectifier.cx_px(), rectifier.cy_px(),
                                               rectifier.focal_px() * rectifier.baseline_m()});
  std::vector<fs::path> names;
  for (const auto& e : fs::directory_iterator(mav0 / "cam0" / "data")) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  ASSERT_GE(names.size(), 30U);
  Isometry3 pose = Isometry3::Identity();
  int tracking = 0;
  for (const auto& name : names) {
    const auto p = rectifier.rectify(cv::imread((mav0 / "cam0" / "data" / name).string(), cv::IMREAD_GRAYSCALE),
                                     cv::imread((mav0 / "cam1" / "data" / name).string(), cv::IMREAD_GRAYSCALE));
    const StereoVoResult r = vo.process(p.left, p.right);
    if (r.status == StereoVoResult::Status::kTracking) {
      ++tracking;
      pose = pose * r.T_prev_curr;
    }
  }
  std::printf("EuRoC still: %d of %zu frames tracked, moved %.4f m, turned %.4f deg\n", tracking, names.size(),
              pose.translation().norm(), Eigen::AngleAxisd(pose.linear()).angle() * 180.0 / M_PI);
  EXPECT_EQ(tracking, static_cast<int>(names.size()) - 1);
  EXPECT_LT(pose.translation().norm(), 0.01) << "the issue's target: drift within 1 cm over the 1.5 s";
  EXPECT_LT(Eigen::AngleAxisd(pose.linear()).angle(), 0.1 * M_PI / 180.0);
}

TEST(StereoVo, BlackDuplicatedAndMismatchedFrames) {
  // A textured pair: random blocks, the right image the left shifted by 8 px (a plane at
  // z = f B / 8).
  cv::Mat left(240, 320, CV_8UC1);
  cv::RNG rng(7);
  for (int y = 0; y < left.rows; y += 4) {
    for (int x = 0; x < left.cols; x += 4) left(cv::Rect(x, y, 4, 4)).setTo(rng.uniform(0, 256));
  }
  cv::Mat right(left.size(), CV_8UC1, cv::Scalar(0));
  left(cv::Rect(8, 0, left.cols - 8, left.rows)).copyTo(right(cv::Rect(0, 0, left.cols - 8, left.rows)));
  StereoVo vo(StereoVoOptions{}, StereoGeometry{300.0, 159.5, 119.5, 60.0});
  EXPECT_EQ(vo.process(left, right).status, StereoVoResult::Status::kStarted);
  // The same pair again: no motion, tracked.
  const StereoVoResult same = vo.process(left, right);
  ASSERT_EQ(same.status, StereoVoResult::Status::kTracking);
  EXPECT_LT(same.T_prev_curr.translation().norm(), 1e-3);
  EXPECT_TRUE(same.covariance.allFinite());
  // A black frame: lost, no pose, nothing NaN; then the pair again starts afresh.
  const cv::Mat black(left.size(), CV_8UC1, cv::Scalar(0));
  const StereoVoResult lost = vo.process(black, black);
  EXPECT_EQ(lost.status, StereoVoResult::Status::kLost);
  EXPECT_TRUE(lost.T_prev_curr.matrix().allFinite());
  const StereoVoResult still_lost = vo.process(black, black);
  EXPECT_EQ(still_lost.status, StereoVoResult::Status::kLost);
  EXPECT_EQ(vo.process(left, right).status, StereoVoResult::Status::kStarted);
  EXPECT_EQ(vo.process(left, right).status, StereoVoResult::Status::kTracking);
  // Saturated frames are black ones.
  const cv::Mat white(left.size(), CV_8UC1, cv::Scalar(255));
  EXPECT_EQ(vo.process(white, white).status, StereoVoResult::Status::kLost);
  // Wrong types and sizes are errors.
  EXPECT_THROW((void)vo.process(cv::Mat(240, 320, CV_8UC3), cv::Mat(240, 320, CV_8UC3)), InputError);
  EXPECT_THROW((void)vo.process(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), cv::Mat(100, 100, CV_8UC1, cv::Scalar(0))),
               InputError);
  EXPECT_THROW(StereoVo(StereoVoOptions{}, StereoGeometry{300.0, 159.5, 119.5, 0.0}), InputError);
  StereoVoOptions bad;
  bad.keyframe_min_inliers = 3;
  EXPECT_THROW(StereoVo(bad, StereoGeometry{300.0, 159.5, 119.5, 60.0}), InputError);
}
