// The stereo tree detector on synthetic disparity images of known geometry.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vtb/core/error.hpp"
#include "vtb/perception/stereo_tree_detector.hpp"

namespace vtb::perception {
namespace {

/// The optical frame of a level camera at the base origin (x right, y down, z forward).
Isometry3 level_optical() {
  Isometry3 T = Isometry3::Identity();
  T.linear() << 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0;
  return T;
}

/// NaN everywhere but a vertical bar of disparity `d` over columns [u0, u0 + width).
cv::Mat bar(int u0, int width, float d, int top = 10, int bottom = 140) {
  cv::Mat m(150, 200, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  m(cv::Rect(u0, top, width, bottom - top + 1)).setTo(d);
  return m;
}

constexpr StereoGeometry kGeometry{200.0, 99.5, 74.5, 60.0};  // f 200 px, B 0.3 m

TEST(StereoTreeDetector, ABarOfConstantDisparityIsATrunkAtItsPlace) {
  StereoTreeDetectorOptions o;
  o.edge_fattening_px = 0.0;
  // 20 px wide at d = 20 px: surface at z = 3 m; r = w z / (2 f - w) = 20 * 3 / 380.
  StereoTreeStats stats;
  const LandmarkObservations found = detect_stereo_trees(bar(90, 20, 20.0F), kGeometry, level_optical(), o, nullptr, &stats);
  ASSERT_EQ(found.landmarks.size(), 1U);
  const double r = 20.0 * 3.0 / 380.0;
  EXPECT_NEAR(found.landmarks[0].x_m, 3.0 + r, 1e-9);
  EXPECT_NEAR(found.landmarks[0].y_m, 0.0, 1e-9);
  EXPECT_NEAR(found.landmarks[0].diameter_m, 2.0 * r, 1e-9);
  EXPECT_EQ(stats.detections, 1U);
  // Off to the left: column 40 -> bearing atan((99.5 - 49.5) / 200) to the left.
  const LandmarkObservations left = detect_stereo_trees(bar(40, 20, 20.0F), kGeometry, level_optical(), o);
  ASSERT_EQ(left.landmarks.size(), 1U);
  EXPECT_NEAR(left.landmarks[0].bearing_rad, std::atan2(50.0, 200.0), 1e-3);
}

TEST(StereoTreeDetector, WideShortOrFarRegionsAreNotTrunks) {
  const StereoTreeDetectorOptions o;
  EXPECT_TRUE(detect_stereo_trees(bar(20, 160, 20.0F), kGeometry, level_optical(), o).landmarks.empty()) << "a wall";
  EXPECT_TRUE(detect_stereo_trees(bar(90, 20, 20.0F, 100, 130), kGeometry, level_optical(), o).landmarks.empty())
      << "a stone: 31 rows at 3 m are 0.47 m high";
  EXPECT_TRUE(detect_stereo_trees(bar(90, 6, 2.0F), kGeometry, level_optical(), o).landmarks.empty()) << "30 m away";
  EXPECT_TRUE(detect_stereo_trees(cv::Mat(150, 200, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN())),
                                  kGeometry, level_optical(), o)
                  .landmarks.empty());
}

TEST(StereoTreeDetector, ATrunkInPiecesIsOneTree) {
  // The upper and lower parts of one trunk (each 1.0-1.05 m high at 3 m), cut by a band without
  // estimates: one tree, the bigger piece's; with merging off, two.
  cv::Mat d = bar(90, 20, 20.0F, 5, 145);
  d(cv::Rect(0, 72, 200, 4)).setTo(std::numeric_limits<float>::quiet_NaN());
  StereoTreeDetectorOptions o;
  o.min_height_m = 0.9;
  StereoTreeStats stats;
  EXPECT_EQ(detect_stereo_trees(d, kGeometry, level_optical(), o, nullptr, &stats).landmarks.size(), 1U);
  EXPECT_EQ(stats.merged, 1U);
  StereoTreeDetectorOptions apart = o;
  apart.merge_distance_m = 0.0;
  EXPECT_EQ(detect_stereo_trees(d, kGeometry, level_optical(), apart).landmarks.size(), 2U);
  // Two trunks 1.5 m apart (100 px at 3 m) stay two.
  cv::Mat two = bar(40, 20, 20.0F);
  two(cv::Rect(140, 10, 20, 131)).setTo(20.0F);
  EXPECT_EQ(detect_stereo_trees(two, kGeometry, level_optical(), o).landmarks.size(), 2U);
}

TEST(StereoTreeDetector, BadInputIsAnError) {
  const StereoTreeDetectorOptions o;
  EXPECT_THROW((void)detect_stereo_trees(cv::Mat(10, 10, CV_8U), kGeometry, level_optical(), o), InputError);
  EXPECT_THROW((void)detect_stereo_trees(bar(90, 20, 20.0F), StereoGeometry{200.0, 99.5, 74.5, 0.0}, level_optical(), o),
               InputError);
  auto bad = [](auto change) {
    StereoTreeDetectorOptions x;
    change(x);
    EXPECT_THROW(x.validate(), InputError);
  };
  bad([](StereoTreeDetectorOptions& x) { x.region_tolerance = 0.0; });
  bad([](StereoTreeDetectorOptions& x) { x.max_diameter_m = x.min_diameter_m; });
  bad([](StereoTreeDetectorOptions& x) { x.min_height_m = 0.0; });
  bad([](StereoTreeDetectorOptions& x) { x.edge_fattening_px = -1.0; });
}

}  // namespace
}  // namespace vtb::perception
