// `vtb stereo` end to end: the Middlebury bad-pixel rates as one JSON line, the disparity file,
// a rectified EuRoC pair, and bad input (exit status 2, the file named).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "../support/run_vtb.hpp"

namespace {

namespace fs = std::filesystem;
using vtb::test::Result;
using vtb::test::scratch;
using vtb::test::vtb;

fs::path data(const std::string& relative) {
  const char* dir = std::getenv("VTB_DATA_DIR");
  return dir == nullptr ? fs::path() : fs::path(dir) / relative;
}

nlohmann::json last_json_line(const std::string& output) {
  const std::size_t start = output.rfind('{');
  return nlohmann::json::parse(output.substr(start == std::string::npos ? 0 : start));
}

TEST(StereoCommand, ScoresConesAgainstItsGroundTruth) {
  const fs::path left = data("middlebury_cones/cones_left.pgm");
  if (left.empty() || !fs::exists(left)) GTEST_SKIP() << "middlebury_cones not in VTB_DATA_DIR";
  const fs::path out = scratch("stereo-cones", true);
  const Result r = vtb("stereo " + left.string() + " " + data("middlebury_cones/cones_right.pgm").string() +
                       " --gt " + data("middlebury_cones/cones_gt_disp_left_x4.png").string() +
                       " --gt-scale 4 -o " + (out / "d.pfm").string() + " --view " + (out / "v.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json j = last_json_line(r.output);
  EXPECT_LE(j.at("bad_all").get<double>(), 0.15) << r.output;  // measured 0.110
  EXPECT_LE(j.at("bad_nonocc").get<double>(), 0.06) << r.output;  // measured 0.037
  EXPECT_EQ(j.at("gt_pixels").get<int>(), 163321);
  EXPECT_TRUE(fs::exists(out / "d.pfm"));
  EXPECT_TRUE(fs::exists(out / "v.png"));
  // --set reaches the component: the textbook setting scores as OpenCV's SGBM alone.
  const Result t = vtb("stereo " + left.string() + " " + data("middlebury_cones/cones_right.pgm").string() +
                       " --gt " + data("middlebury_cones/cones_gt_disp_left_x4.png").string() +
                       " --gt-scale 4 --set mode=sgbm --set block_size=5 --set speckle_window_px=0"
                       " --set lr_check=false --set pad_left=false --set fill_holes=false");
  ASSERT_EQ(t.status, 0) << t.output;
  EXPECT_NEAR(last_json_line(t.output).at("bad_all").get<double>(), 0.234, 0.005) << t.output;
}

TEST(StereoCommand, RectifiesWithACalibration) {
  const fs::path mav0 = data("euroc_v1_01_micro/mav0");
  if (mav0.empty() || !fs::exists(mav0 / "cam0" / "sensor.yaml")) GTEST_SKIP() << "euroc_v1_01_micro not in VTB_DATA_DIR";
  fs::path image;
  for (const auto& e : fs::directory_iterator(mav0 / "cam0" / "data")) {
    if (image.empty() || e.path() < image) image = e.path();
  }
  const fs::path right = mav0 / "cam1" / "data" / image.filename();
  const fs::path out = scratch("stereo-euroc", true);
  const Result r = vtb("stereo " + image.string() + " " + right.string() + " --calibration " + mav0.string() + " -o " +
                       (out / "d.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("752x480 disparity"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out / "d.png"));
}

TEST(StereoCommand, BadInputExitsWithStatus2) {
  const fs::path out = scratch("stereo-bad", true);
  const Result missing = vtb("stereo /nonexistent/l.png /nonexistent/r.png -o " + (out / "d.pfm").string());
  EXPECT_EQ(missing.status, 2) << missing.output;
  EXPECT_NE(missing.output.find("/nonexistent/l.png"), std::string::npos) << missing.output;
  const Result bad_set = vtb("stereo a.png b.png -o " + (out / "d.pfm").string() + " --set block_size=4");
  EXPECT_EQ(bad_set.status, 2) << bad_set.output;
  EXPECT_NE(bad_set.output.find("block_size"), std::string::npos) << bad_set.output;
  const Result bad_ext = vtb("stereo a.png b.png -o " + (out / "d.jpg").string());
  EXPECT_EQ(bad_ext.status, 2) << bad_ext.output;
  const Result nothing = vtb("stereo a.png b.png");
  EXPECT_EQ(nothing.status, 2) << nothing.output;
  EXPECT_FALSE(fs::exists(out / "d.pfm"));
}

}  // namespace
