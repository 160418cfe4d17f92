// `vtb stereo` end to end: the Middlebury bad-pixel rates as one JSON line, the disparity file,
// a rectified EuRoC pair, `vtb stereo detect` on a Devon Island pair, and bad input (exit status
// 2, the file named).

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

TEST(StereoCommand, DetectFindsTheBouldersOfADevonIslandPair) {
  // Pair 2: two boulders 4-7 m away on the left, gravel to the right. The geometry is the data
  // set's documented one scaled to 1280 x 960 (f 969 px, 0.24 m); the camera's height and pitch
  // are not documented (1 m and 0.3 rad here: a guess from the view).
  const fs::path left = data("devon_island_stereo3/devon2-left.ppm");
  if (left.empty() || !fs::exists(left)) GTEST_SKIP() << "devon_island_stereo3 not in VTB_DATA_DIR";
  const fs::path out = scratch("stereo-detect", true);
  const Result r = vtb("stereo detect " + left.string() + " " + data("devon_island_stereo3/devon2-right.ppm").string() +
                       " --fx-px 969 --baseline-m 0.24 --height-m 1.0 --pitch-rad 0.3 --set num_disparities=192"
                       " --detectors rocks --colour -o " + (out / "det.png").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "det.png"));
  const std::size_t line = r.output.rfind("\n{");
  const nlohmann::json j = nlohmann::json::parse(r.output.substr(line == std::string::npos ? 0 : line + 1));
  int boulders = 0;
  for (const auto& d : j.at("detections")) {
    EXPECT_EQ(d.at("class").get<std::string>(), "rock");
    const double range = d.at("range_m").get<double>();
    const double u = d.at("u_px").get<double>();
    // Measured: 0.84 m at 5.3 m and 1.14 m at 6.1 m (the two boulders, u < 450), and a 0.46 m
    // shadowed face in front of the second one.
    if (range > 4.0 && range < 7.0 && u < 450.0 && d.at("diameter_m").get<double>() > 0.6) ++boulders;
  }
  EXPECT_EQ(boulders, 2) << r.output;
  EXPECT_EQ(j.at("trees").get<int>(), 0);
}

TEST(StereoCommand, DetectNeedsTheGeometry) {
  const fs::path out = scratch("stereo-detect-bad", true);
  const Result no_geometry = vtb("stereo detect a.png b.png -o " + (out / "det.png").string());
  EXPECT_EQ(no_geometry.status, 2) << no_geometry.output;
  EXPECT_NE(no_geometry.output.find("--calibration"), std::string::npos) << no_geometry.output;
  const Result bad_detectors =
      vtb("stereo detect a.png b.png --fx-px 500 --baseline-m 0.3 --detectors cars -o " + (out / "det.png").string());
  EXPECT_EQ(bad_detectors.status, 2) << bad_detectors.output;
  EXPECT_NE(bad_detectors.output.find("--detectors"), std::string::npos) << bad_detectors.output;
  const Result bad_set = vtb("stereo detect a.png b.png --fx-px 500 --baseline-m 0.3 --rock-set fill_block_px=4 -o " +
                             (out / "det.png").string());
  EXPECT_EQ(bad_set.status, 2) << bad_set.output;
  EXPECT_NE(bad_set.output.find("fill_block_px"), std::string::npos) << bad_set.output;
  const Result missing =
      vtb("stereo detect /nonexistent/l.png /nonexistent/r.png --fx-px 500 --baseline-m 0.3 -o " + (out / "det.png").string());
  EXPECT_EQ(missing.status, 2) << missing.output;
  EXPECT_NE(missing.output.find("/nonexistent/l.png"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(out / "det.png"));
}

}  // namespace
