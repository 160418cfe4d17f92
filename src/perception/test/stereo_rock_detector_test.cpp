// The stereo rock detector on synthetic disparity images: a camera 1.5 m over flat ground, looking
// 0.3 rad down, and half-ellipsoid rocks on the ground, ray-cast exactly.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "vtb/core/error.hpp"
#include "vtb/perception/stereo_rock_detector.hpp"

namespace vtb::perception {
namespace {

constexpr double kHeight = 1.5;
constexpr double kPitch = 0.3;
constexpr StereoGeometry kGeometry{400.0, 199.5, 149.5, 120.0};  // 400 x 300 px, f 400 px, B 0.3 m

/// The optical frame (x right, y down, z forward) of the camera in base_link.
Isometry3 camera_optical() {
  Isometry3 level = Isometry3::Identity();
  level.linear() << 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0;
  Isometry3 T = Isometry3::Identity();
  T.translation() = Vec3(0.0, 0.0, kHeight);
  T.linear() = Eigen::AngleAxisd(kPitch, Vec3::UnitY()).toRotationMatrix();  // positive pitch looks down
  return T * level;
}

struct Rock {
  Vec2 centre;
  double radius;  // horizontal semi-axis
  double height;  // vertical semi-axis (half-ellipsoid on z = 0)
};

/// The exact disparity of flat ground with half-ellipsoid rocks (NaN above the horizon); object
/// ids 0 (ground) or 1 + rock index.
cv::Mat render(const std::vector<Rock>& rocks, cv::Mat* ids = nullptr) {
  cv::Mat d(300, 400, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  if (ids != nullptr) *ids = cv::Mat(300, 400, CV_32S, cv::Scalar(-1));
  const Isometry3 T = camera_optical();
  const Vec3 o = T.translation();
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 0; x < d.cols; ++x) {
      const Vec3 ray_optical((x - kGeometry.cx_px) / kGeometry.fx_px, (y - kGeometry.cy_px) / kGeometry.fx_px, 1.0);
      const Vec3 ray = T.linear() * ray_optical;  // not unit: its optical z is 1, so t is the depth
      double best = std::numeric_limits<double>::infinity();
      int id = -1;
      if (ray.z() < 0.0) {
        best = -o.z() / ray.z();
        id = 0;
      }
      for (std::size_t k = 0; k < rocks.size(); ++k) {
        const Rock& r = rocks[k];
        // (p - c) scaled to the unit sphere: |((o + t ray) - c) ./ (a, a, c)|^2 = 1.
        const Vec3 s(1.0 / r.radius, 1.0 / r.radius, 1.0 / r.height);
        const Vec3 oc = (o - Vec3(r.centre.x(), r.centre.y(), 0.0)).cwiseProduct(s);
        const Vec3 rs = ray.cwiseProduct(s);
        const double a = rs.squaredNorm();
        const double b = 2.0 * oc.dot(rs);
        const double c = oc.squaredNorm() - 1.0;
        const double disc = b * b - 4.0 * a * c;
        if (disc < 0.0) continue;
        const double t = (-b - std::sqrt(disc)) / (2.0 * a);
        if (t > 0.0 && t < best && o.z() + t * ray.z() >= 0.0) {
          best = t;
          id = static_cast<int>(k) + 1;
        }
      }
      if (std::isfinite(best)) d.at<float>(y, x) = static_cast<float>(kGeometry.fb_px_m / best);
      if (ids != nullptr) ids->at<std::int32_t>(y, x) = id;
    }
  }
  return d;
}

TEST(StereoRockDetector, ARockOnFlatGroundIsFoundAtItsPlaceWithItsSize) {
  // 0.8 m across and 0.4 m high, 5 m ahead and 0.5 m to the left.
  cv::Mat ids;
  const cv::Mat d = render({{Vec2(5.0, 0.5), 0.4, 0.4}}, &ids);
  StereoRockStats stats;
  const std::vector<StereoRock> rocks =
      detect_stereo_rocks(d, kGeometry, camera_optical(), StereoRockDetectorOptions{}, &ids, &stats);
  ASSERT_EQ(rocks.size(), 1U) << "contours " << stats.contours << ", too few pixels " << stats.too_few_pixels
                              << ", size " << stats.rejected_size << ", height " << stats.rejected_height;
  const LandmarkObservation& l = rocks[0].landmark;
  EXPECT_EQ(l.landmark_class, "rock");
  EXPECT_NEAR(l.x_m, 5.0, 0.15);
  EXPECT_NEAR(l.y_m, 0.5, 0.05);
  EXPECT_NEAR(l.diameter_m, 0.8, 0.12);
  EXPECT_EQ(l.truth_id, 1U);
  // Range σ from a quarter pixel at z ~ 4.7 m: z^2 0.25 / (f B) = 0.046 m, with 5 cm in quadrature.
  EXPECT_GT(l.covariance[0], 0.04 * 0.04);
  EXPECT_LT(l.covariance[0], 0.1 * 0.1);
}

TEST(StereoRockDetector, FlatGroundAndSmallOrFarRocksGiveNothing) {
  const StereoRockDetectorOptions o;
  StereoRockStats stats;
  EXPECT_TRUE(detect_stereo_rocks(render({}), kGeometry, camera_optical(), o, nullptr, &stats).empty());
  EXPECT_EQ(stats.contours, 0U) << "the ground's own gradient is far below the threshold";
  EXPECT_TRUE(detect_stereo_rocks(render({{Vec2(4.0, 0.0), 0.1, 0.05}}), kGeometry, camera_optical(), o).empty())
      << "a pebble";
  EXPECT_TRUE(detect_stereo_rocks(render({{Vec2(20.0, 0.0), 0.5, 0.5}}), kGeometry, camera_optical(), o).empty())
      << "beyond max_range_m";
  EXPECT_TRUE(detect_stereo_rocks(cv::Mat(300, 400, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN())),
                                  kGeometry, camera_optical(), o)
                  .empty());
}

TEST(StereoRockDetector, OcclusionBordersGoToTheForegroundRock) {
  // What SGBM's left-right check leaves: no disparity in the band of the background that the right
  // camera does not see, left of the rock (as wide as the jump in disparity), and a rock behind.
  const std::vector<Rock> scene{{Vec2(4.0, 0.0), 0.5, 0.4}, {Vec2(8.0, 1.5), 0.6, 0.5}};
  cv::Mat d = render(scene);
  cv::Mat occluded = d.clone();
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 1; x < d.cols; ++x) {
      const float jump = d.at<float>(y, x) - d.at<float>(y, x - 1);
      if (!(jump > 1.0F)) continue;
      for (int k = 1; k <= static_cast<int>(jump) && x - k >= 0; ++k) {
        occluded.at<float>(y, x - k) = std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
  for (const cv::Mat* m : {&d, &occluded}) {
    const std::vector<StereoRock> rocks = detect_stereo_rocks(*m, kGeometry, camera_optical(), StereoRockDetectorOptions{});
    ASSERT_EQ(rocks.size(), 2U);
    EXPECT_NEAR(rocks[0].landmark.x_m, 4.0, 0.15) << "nearest first";
    EXPECT_NEAR(rocks[0].landmark.diameter_m, 1.0, 0.15);
    EXPECT_NEAR(rocks[1].landmark.x_m, 8.0, 0.3);
    EXPECT_NEAR(rocks[1].landmark.y_m, 1.5, 0.1);
    EXPECT_NEAR(rocks[1].landmark.diameter_m, 1.2, 0.2);
  }
}

TEST(StereoRockDetector, NoisyDisparitiesWithHolesStillGiveTheRock) {
  // Disparity noise of 0.15 px and 10 % of the pixels unmatched, fixed seed.
  cv::Mat d = render({{Vec2(6.0, -0.8), 0.35, 0.3}});
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0F, 0.15F);
  std::uniform_real_distribution<float> u(0.0F, 1.0F);
  for (int y = 0; y < d.rows; ++y) {
    for (int x = 0; x < d.cols; ++x) {
      float& v = d.at<float>(y, x);
      v = u(rng) < 0.1F ? std::numeric_limits<float>::quiet_NaN() : v + noise(rng);
    }
  }
  const std::vector<StereoRock> rocks = detect_stereo_rocks(d, kGeometry, camera_optical(), StereoRockDetectorOptions{});
  ASSERT_EQ(rocks.size(), 1U);
  EXPECT_NEAR(rocks[0].landmark.x_m, 6.0, 0.25);
  EXPECT_NEAR(rocks[0].landmark.y_m, -0.8, 0.1);
  EXPECT_NEAR(rocks[0].landmark.diameter_m, 0.7, 0.15);
}

TEST(StereoRockDetector, BadInputIsAnError) {
  const StereoRockDetectorOptions o;
  EXPECT_THROW((void)detect_stereo_rocks(cv::Mat(10, 10, CV_8U), kGeometry, camera_optical(), o), InputError);
  EXPECT_THROW((void)detect_stereo_rocks(render({}), StereoGeometry{400.0, 199.5, 149.5, 0.0}, camera_optical(), o),
               InputError);
  auto bad = [](auto change) {
    StereoRockDetectorOptions x;
    change(x);
    EXPECT_THROW(x.validate(), InputError);
  };
  bad([](StereoRockDetectorOptions& x) { x.fill_block_px = 4; });
  bad([](StereoRockDetectorOptions& x) { x.edge_threshold = 0.0; });
  bad([](StereoRockDetectorOptions& x) { x.min_contour_px = 4; });
  bad([](StereoRockDetectorOptions& x) { x.max_diameter_m = x.min_diameter_m; });
  bad([](StereoRockDetectorOptions& x) { x.centre_depth_fraction = 1.5; });
}

}  // namespace
}  // namespace vtb::perception
