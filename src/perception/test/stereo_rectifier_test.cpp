// Rectification of a real calibrated pair (EuRoC V1_01, when present): after it, the two images of
// a scene point lie on one row; before it they do not.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vtb/core/error.hpp"
#include "vtb/perception/stereo_rectifier.hpp"

using namespace vtb;
using namespace vtb::perception;
namespace fs = std::filesystem;

namespace {

fs::path euroc() {
  const char* dir = std::getenv("VTB_DATA_DIR");
  return dir ? fs::path(dir) / "euroc_v1_01_micro" / "mav0" : fs::path();
}

struct Rows {
  std::size_t matches = 0;
  double median_abs_dy = 0.0;   // |y_left - y_right| [px]
  double positive_dx = 0.0;     // share of matches with x_left > x_right
  double within_1px = 0.0;      // share of matches with |dy| <= 1 px
};

// ORB features matched left <-> right (cross-checked, Hamming distance <= 40).
Rows rows_of(const cv::Mat& left, const cv::Mat& right) {
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(1500);
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  orb->detectAndCompute(left, cv::noArray(), kl, dl);
  orb->detectAndCompute(right, cv::noArray(), kr, dr);
  cv::BFMatcher matcher(cv::NORM_HAMMING, true);
  std::vector<cv::DMatch> m;
  matcher.match(dl, dr, m);
  std::vector<double> dy;
  std::size_t positive = 0, within = 0;
  for (const auto& x : m) {
    if (x.distance > 40) continue;
    const cv::Point2f a = kl[static_cast<std::size_t>(x.queryIdx)].pt, b = kr[static_cast<std::size_t>(x.trainIdx)].pt;
    dy.push_back(std::abs(a.y - b.y));
    positive += a.x > b.x;
    within += std::abs(a.y - b.y) <= 1.0f;
  }
  Rows r;
  r.matches = dy.size();
  if (dy.empty()) return r;
  std::nth_element(dy.begin(), dy.begin() + static_cast<std::ptrdiff_t>(dy.size() / 2), dy.end());
  r.median_abs_dy = dy[dy.size() / 2];
  r.positive_dx = static_cast<double>(positive) / static_cast<double>(r.matches);
  r.within_1px = static_cast<double>(within) / static_cast<double>(r.matches);
  return r;
}

}  // namespace

// Three pairs of the excerpt: the raw images' matches are ~12 px apart in rows (the cameras are
// 0.8 degrees apart and their principal rows 7 px; measured median 12.1 px); rectified, the median
// is half a pixel or less and half or more are within 1 px (measured: 0 px, 64-67 %; raw 0-1 %),
// with the left image's point to the right (disparity > 0) for 90 % (most of the rest are wrong
// matches: ORB, cross-checked, no geometric test). The rectified baseline is the calibration's.
TEST(StereoRectifier, PutsTheEurocPairsMatchesOnOneRow) {
  const fs::path mav0 = euroc();
  if (mav0.empty() || !fs::exists(mav0 / "cam0" / "sensor.yaml") || !fs::exists(mav0 / "cam1" / "data"))
    GTEST_SKIP() << "EuRoC excerpt not found (VTB_DATA_DIR/euroc_v1_01_micro)";
  const StereoCalibration c = read_euroc_stereo(mav0 / "cam0" / "sensor.yaml", mav0 / "cam1" / "sensor.yaml");
  const StereoRectifier rectifier(c);
  EXPECT_NEAR(rectifier.baseline_m(), c.baseline_m(), 1e-9);
  EXPECT_GT(rectifier.focal_px(), 300.0);
  EXPECT_LT(rectifier.focal_px(), 460.0);
  std::vector<fs::path> names;
  for (const auto& e : fs::directory_iterator(mav0 / "cam0" / "data")) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  ASSERT_GE(names.size(), 21U);
  for (const std::size_t k : {0U, 10U, 20U}) {
    const cv::Mat left = cv::imread((mav0 / "cam0" / "data" / names[k]).string(), cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread((mav0 / "cam1" / "data" / names[k]).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(left.empty());
    ASSERT_FALSE(right.empty());
    const Rows raw = rows_of(left, right);
    const StereoRectifier::Pair p = rectifier.rectify(left, right);
    ASSERT_EQ(p.left.size(), left.size());
    ASSERT_EQ(p.left.type(), left.type());
    const Rows rect = rows_of(p.left, p.right);
    SCOPED_TRACE(names[k].string());
    std::printf("%s: raw %zu matches, median |dy| %.2f px, %.0f %% within 1 px; rectified %zu, %.2f px, %.0f %% within 1 px, "
                "%.0f %% with d > 0\n",
                names[k].c_str(), raw.matches, raw.median_abs_dy, 100.0 * raw.within_1px, rect.matches, rect.median_abs_dy,
                100.0 * rect.within_1px, 100.0 * rect.positive_dx);
    EXPECT_GE(raw.median_abs_dy, 5.0);
    EXPECT_LE(raw.within_1px, 0.05);
    EXPECT_GE(rect.within_1px, 0.5);
    EXPECT_GE(rect.matches, 100U);
    EXPECT_LE(rect.median_abs_dy, 0.5);
    EXPECT_GE(rect.positive_dx, 0.9);
  }
}

TEST(StereoRectifier, BadInputIsAnInputError) {
  StereoCalibration c;
  c.left = PinholeCamera{64, 48, 50.0, 50.0, 32.0, 24.0, {}};
  c.right = c.left;
  c.T_left_right.translation() = Vec3(0.1, 0.0, 0.0);
  EXPECT_THROW(StereoRectifier(c, 1.5), InputError);
  const StereoRectifier r(c);
  EXPECT_NEAR(r.baseline_m(), 0.1, 1e-12);
  EXPECT_NEAR(r.depth_m(5.0), r.focal_px() * 0.1 / 5.0, 1e-12);
  EXPECT_FALSE(std::isfinite(r.depth_m(0.0)));
  EXPECT_THROW((void)r.rectify(cv::Mat(10, 10, CV_8UC1), cv::Mat(48, 64, CV_8UC1)), InputError);
  c.right.width = 65;
  EXPECT_THROW(StereoRectifier{c}, InputError);
  c.right.width = 64;
  c.T_left_right.translation() = Vec3::Zero();
  EXPECT_THROW(StereoRectifier{c}, InputError);
}
