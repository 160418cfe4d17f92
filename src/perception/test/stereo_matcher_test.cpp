// The disparity stage: a synthetic pair of known disparity, the occlusion mask derived from a
// ground truth, bad input, and the Middlebury pairs of VTB_DATA_DIR (bad-pixel rates at 1 px).

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <random>
#include <unistd.h>

#include "vtb/core/error.hpp"
#include "vtb/perception/stereo_matcher.hpp"

namespace vtb::perception {
namespace {

// A random texture (blurred noise, so that the matching cost has a clear minimum) and the same
// texture seen `disparity` px further left: the right image of a fronto-parallel plane.
struct Pair {
  cv::Mat left, right;
};
Pair shifted_texture(int width, int height, int disparity, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat wide(height, width + disparity, CV_8UC1);
  for (int y = 0; y < wide.rows; ++y) {
    for (int x = 0; x < wide.cols; ++x) wide.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(byte(rng));
  }
  cv::GaussianBlur(wide, wide, cv::Size(3, 3), 0.8);
  // left(x) = wide(x), right(x) = wide(x + disparity): left(x) = right(x - disparity).
  return {wide(cv::Rect(0, 0, width, height)).clone(), wide(cv::Rect(disparity, 0, width, height)).clone()};
}

double fraction_near(const cv::Mat& disparity, double value, double tolerance, int from_column = 0) {
  std::size_t near = 0;
  std::size_t all = 0;
  for (int y = 0; y < disparity.rows; ++y) {
    for (int x = from_column; x < disparity.cols; ++x) {
      ++all;
      const float d = disparity.at<float>(y, x);
      if (!std::isnan(d) && std::abs(d - value) <= tolerance) ++near;
    }
  }
  return static_cast<double>(near) / static_cast<double>(all);
}

TEST(StereoMatcher, FindsTheDisparityOfAShiftedTexture) {
  const Pair p = shifted_texture(320, 120, 12, 1);
  const StereoMatcher matcher{StereoMatcherOptions{}};
  const Disparity d = matcher.match(p.left, p.right);
  ASSERT_EQ(d.disparity.type(), CV_32F);
  ASSERT_EQ(d.disparity.size(), p.left.size());
  // Every column from the 12th on has its match in the right image; the padding lets the
  // matcher find those of the first num_disparities columns too.
  EXPECT_GT(fraction_near(d.disparity, 12.0, 0.25, 12), 0.97);
  EXPECT_GT(fraction_near(d.disparity(cv::Rect(12, 0, 52, 120)), 12.0, 0.25), 0.95);
  EXPECT_GT(cv::countNonZero(d.valid), static_cast<int>(0.95 * 320 * 120));
}

TEST(StereoMatcher, WithoutPaddingTheFirstColumnsHaveNoEstimate) {
  const Pair p = shifted_texture(320, 60, 12, 2);
  StereoMatcherOptions o;
  o.pad_left = false;
  o.fill_holes = false;
  const Disparity d = StereoMatcher(o).match(p.left, p.right);
  EXPECT_EQ(cv::countNonZero(d.valid(cv::Rect(0, 0, o.num_disparities, 60))), 0);
  for (int y = 0; y < 60; ++y) EXPECT_TRUE(std::isnan(d.disparity.at<float>(y, 10)));
  EXPECT_GT(fraction_near(d.disparity, 12.0, 0.25, o.num_disparities), 0.97);
}

TEST(StereoMatcher, FillsHolesFromTheBackgroundAndKeepsThemApart) {
  // A foreground square (disparity 20) on a background plane (8): left of the square the
  // background is hidden from the right camera; filled pixels take the background's disparity.
  const Pair bg = shifted_texture(200, 100, 8, 3);
  const Pair fg = shifted_texture(200, 100, 20, 4);
  cv::Mat left = bg.left.clone();
  cv::Mat right = bg.right.clone();
  fg.left(cv::Rect(100, 30, 40, 40)).copyTo(left(cv::Rect(100, 30, 40, 40)));
  fg.right(cv::Rect(80, 30, 40, 40)).copyTo(right(cv::Rect(80, 30, 40, 40)));
  StereoMatcherOptions o;
  o.fill_holes = false;
  const Disparity raw = StereoMatcher(o).match(left, right);
  o.fill_holes = true;
  const Disparity filled = StereoMatcher(o).match(left, right);
  EXPECT_GT(fraction_near(raw.disparity(cv::Rect(105, 35, 30, 30)), 20.0, 0.5), 0.9);
  // The occluded strip (columns 88..99 of rows 30..69) has no estimate before filling ...
  const cv::Rect strip(90, 35, 8, 30);
  EXPECT_LT(cv::countNonZero(raw.valid(strip)), 0.2 * strip.area());
  // ... and the background's disparity after it, marked as not matched.
  std::size_t holes = 0;
  std::size_t background = 0;
  for (int y = strip.y; y < strip.br().y; ++y) {
    for (int x = strip.x; x < strip.br().x; ++x) {
      if (raw.valid.at<std::uint8_t>(y, x) != 0) continue;
      ++holes;
      if (std::abs(filled.disparity.at<float>(y, x) - 8.0F) <= 0.5F) ++background;
    }
  }
  EXPECT_GT(holes, 0.8 * strip.area());
  // (Measured 208 of 228: a few wrong matches at the hole's left edge, by 2 px, are its nearest
  // estimates on some rows.)
  EXPECT_GT(static_cast<double>(background), 0.85 * static_cast<double>(holes));
  EXPECT_EQ(cv::countNonZero(filled.valid != raw.valid), 0);
  EXPECT_EQ(fraction_near(filled.disparity, 1e9, 1e12), 1.0);  // no NaN left
}

TEST(StereoMatcher, WholePixelsWithoutSubpixel) {
  const Pair p = shifted_texture(160, 40, 7, 5);
  StereoMatcherOptions o;
  o.subpixel = false;
  const Disparity d = StereoMatcher(o).match(p.left, p.right);
  for (int y = 0; y < d.disparity.rows; ++y) {
    for (int x = 0; x < d.disparity.cols; ++x) {
      const float v = d.disparity.at<float>(y, x);
      if (!std::isnan(v)) {
        ASSERT_EQ(v, std::round(v));
      }
    }
  }
}

TEST(StereoMatcher, RejectsBadOptionsAndImages) {
  auto bad = [](auto change) {
    StereoMatcherOptions o;
    change(o);
    EXPECT_THROW(StereoMatcher{o}, InputError);
  };
  bad([](StereoMatcherOptions& o) { o.num_disparities = 50; });
  bad([](StereoMatcherOptions& o) { o.num_disparities = 0; });
  bad([](StereoMatcherOptions& o) { o.block_size = 4; });
  bad([](StereoMatcherOptions& o) { o.p2 = o.p1; });
  bad([](StereoMatcherOptions& o) { o.mode = "bm"; });
  bad([](StereoMatcherOptions& o) { o.uniqueness_percent = 101; });
  bad([](StereoMatcherOptions& o) { o.lr_max_diff_px = -1; });
  const StereoMatcher m{StereoMatcherOptions{}};
  const cv::Mat grey(48, 64, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW((void)m.match(grey, cv::Mat(48, 60, CV_8UC1)), InputError);
  EXPECT_THROW((void)m.match(grey, cv::Mat(48, 64, CV_8UC3)), InputError);
  EXPECT_THROW((void)m.match(cv::Mat(48, 64, CV_16UC1), cv::Mat(48, 64, CV_16UC1)), InputError);
  EXPECT_THROW((void)m.match(cv::Mat(), cv::Mat()), InputError);
}

TEST(DisparityScore, OcclusionFromTheGroundTruth) {
  // Background 5 px, a foreground bar of 15 px at columns 50..69: the 10 background columns left
  // of the bar (40..49) land on 35..44 in the right image, where the bar is (35..54); the first
  // 5 columns land outside the image.
  cv::Mat gt(4, 100, CV_32F, cv::Scalar(5.0F));
  gt(cv::Rect(50, 0, 20, 4)).setTo(15.0F);
  const cv::Mat occ = occlusion_from_gt(gt);
  for (int x = 0; x < 100; ++x) {
    const bool expected = x < 5 || (x >= 40 && x < 50);
    EXPECT_EQ(occ.at<std::uint8_t>(2, x) != 0, expected) << "column " << x;
  }
  cv::Mat estimate = gt.clone();
  estimate(cv::Rect(40, 0, 10, 4)).setTo(std::numeric_limits<float>::quiet_NaN());  // the occluded strip
  estimate.at<float>(0, 80) = 7.5F;                                                     // one wrong pixel
  const DisparityScore s = score_disparity(estimate, gt);
  EXPECT_EQ(s.gt_pixels, 400U);
  EXPECT_EQ(s.nonocc_pixels, 400U - 4U * 15U);
  EXPECT_DOUBLE_EQ(s.bad_all, 41.0 / 400.0);
  EXPECT_DOUBLE_EQ(s.bad_nonocc, 1.0 / 340.0);
  EXPECT_DOUBLE_EQ(s.coverage, 360.0 / 400.0);
  EXPECT_THROW((void)score_disparity(estimate, cv::Mat(4, 99, CV_32F)), InputError);
  EXPECT_THROW((void)score_disparity(estimate, cv::Mat(4, 100, CV_32F, cv::Scalar(0.0F))), InputError);
}

// ---- Middlebury ----

struct MiddleburyPair {
  const char* name;
  const char* left;
  const char* right;
  const char* gt;
  double gt_scale;
};
constexpr MiddleburyPair kPairs[] = {
    {"cones", "middlebury_cones/Cones_LEFT.tif", "middlebury_cones/Cones_RIGHT.tif", "middlebury_cones/Cones_LEFT_GT.tif", 1.0},
    {"venus", "middlebury_venus_tsukuba/venus/im2.png", "middlebury_venus_tsukuba/venus/im6.png",
     "middlebury_venus_tsukuba/venus/disp2.pgm", 8.0},
    {"tsukuba", "middlebury_venus_tsukuba/tsukuba/im3.png", "middlebury_venus_tsukuba/tsukuba/im4.png",
     "middlebury_venus_tsukuba/tsukuba/disp3.pgm", 16.0},
};

std::filesystem::path data_dir() {
  const char* dir = std::getenv("VTB_DATA_DIR");
  return dir != nullptr ? std::filesystem::path(dir) : std::filesystem::path();
}

DisparityScore score_pair(const MiddleburyPair& p, const StereoMatcherOptions& options) {
  const std::filesystem::path root = data_dir();
  const cv::Mat left = read_stereo_image((root / p.left).string(), false);
  const cv::Mat right = read_stereo_image((root / p.right).string(), false);
  const cv::Mat gt = read_disparity((root / p.gt).string(), p.gt_scale);
  return score_disparity(StereoMatcher(options).match(left, right).disparity, gt, 1.0);
}

bool have_middlebury() {
  const std::filesystem::path root = data_dir();
  if (root.empty()) return false;
  for (const MiddleburyPair& p : kPairs) {
    if (!std::filesystem::exists(root / p.gt)) return false;
  }
  return true;
}

TEST(StereoMatcherMiddlebury, DefaultsScoreUnderFifteenPercentOnEveryPair) {
  if (!have_middlebury()) GTEST_SKIP() << "Middlebury pairs not in VTB_DATA_DIR";
  for (const MiddleburyPair& p : kPairs) {
    const DisparityScore s = score_pair(p, StereoMatcherOptions{});
    // Measured 11.0 % (Cones), 2.3 % (Venus), 6.0 % (Tsukuba) with the defaults; pixels without an
    // estimate count as bad, so coverage is complete after hole filling.
    EXPECT_LE(s.bad_all, 0.15) << p.name;
    EXPECT_LE(s.bad_nonocc, s.bad_all) << p.name;
    EXPECT_GT(s.coverage, 0.999) << p.name;
  }
}

TEST(StereoMatcherMiddlebury, TheTextbookSettingIsReproduced) {
  // OpenCV SGBM with a 5x5 block, 64 disparities, uniqueness 10 and nothing else scores 23.4 % on
  // Cones: the figure the defaults are measured against.
  if (!have_middlebury()) GTEST_SKIP() << "Middlebury pairs not in VTB_DATA_DIR";
  StereoMatcherOptions o;
  o.mode = "sgbm";
  o.block_size = 5;
  o.speckle_window_px = 0;
  o.lr_check = false;
  o.pad_left = false;
  o.fill_holes = false;
  const DisparityScore s = score_pair(kPairs[0], o);
  EXPECT_NEAR(s.bad_all, 0.234, 0.005);
}

TEST(StereoFiles, DisparitiesRoundTripThroughPfmAndPng) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("vtb_disparity_" + std::to_string(::getpid()));
  cv::Mat d(3, 4, CV_32F, cv::Scalar(12.25F));
  d.at<float>(1, 2) = std::numeric_limits<float>::quiet_NaN();
  write_disparity((dir / "d.pfm").string(), d);
  write_disparity((dir / "d.png").string(), d);
  for (const char* name : {"d.pfm", "d.png"}) {
    const cv::Mat back = read_disparity((dir / name).string(), std::string(name) == "d.png" ? 256.0 : 1.0);
    ASSERT_EQ(back.size(), d.size()) << name;
    EXPECT_FLOAT_EQ(back.at<float>(0, 0), 12.25F) << name;
    EXPECT_FLOAT_EQ(back.at<float>(1, 2), 0.0F) << name;  // no estimate = unknown
  }
  EXPECT_THROW(write_disparity((dir / "d.jpg").string(), d), InputError);
  std::filesystem::remove_all(dir);
}

TEST(StereoFiles, ReadErrorsNameTheFile) {
  try {
    (void)read_stereo_image("/nonexistent/left.png", false);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/left.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)read_disparity("/nonexistent/gt.pgm", 4.0), InputError);
  EXPECT_THROW((void)read_disparity("/nonexistent/gt.pgm", 0.0), InputError);
}

}  // namespace
}  // namespace vtb::perception
