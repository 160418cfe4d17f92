// The simulation scenarios end to end through the `vtb` command: the Mars traverse and the forest
// run for a few seconds with every sensor at its rate and nothing dropped; the world export; bad
// input (path off the terrain, a sensor in the ground, zero beams or rate, a DEM window outside the
// raster) is exit status 2 with the scenario line.

#include <gtest/gtest.h>

#include "../support/run_vtb.hpp"
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using vtb::test::Result;
using vtb::test::scratch;
using vtb::test::vtb;

std::string source(const std::string& path) { return std::string(VTB_SOURCE_DIR) + "/" + path; }


nlohmann::json run_summary(const std::string& scenario, double seconds, const std::string& name) {
  const fs::path out = scratch(name);
  const Result r = vtb("run " + source(scenario) + " --quiet --duration " + std::to_string(seconds) + " --out " +
                       out.string());
  EXPECT_EQ(r.status, 0) << r.output;
  std::ifstream in(out / "summary.json");
  EXPECT_TRUE(in.good()) << r.output;
  if (!in.good()) return nlohmann::json::object();
  return nlohmann::json::parse(in);
}

// Samples a periodic component publishes in `seconds` (both ends included).
std::uint64_t expected(double rate_hz, double seconds) {
  return static_cast<std::uint64_t>(std::llround(rate_hz * seconds)) + 1;
}

void expect_rates(const nlohmann::json& summary, double seconds) {
  ASSERT_TRUE(summary.contains("components"));
  for (const auto& [name, c] : summary["components"].items()) {
    EXPECT_EQ(c["dropped"].get<std::uint64_t>(), 0u) << name;
    if (name == "board") continue;
    if (!c["params"].contains("rate_hz")) {
      // A triggered error model: one output sample per input sample. (Detectors, the landmark
      // merge, the Visual GPS and the scorers have their own rules, tested where they live.)
      if (c["type"].get<std::string>().rfind("error.", 0) != 0) continue;
      for (const auto& [port, o] : c["outputs"].items()) {
        std::uint64_t received = 0;
        for (const auto& [in_name, in] : c["inputs"].items()) received += in["received"].get<std::uint64_t>();
        EXPECT_EQ(o["published"].get<std::uint64_t>(), received) << name << "." << port;
      }
      continue;
    }
    const double rate = c["params"]["rate_hz"].get<double>();
    EXPECT_EQ(c["ticks"].get<std::uint64_t>(), expected(rate, seconds)) << name;
    for (const auto& [port, o] : c["outputs"].items()) {
      EXPECT_EQ(o["published"].get<std::uint64_t>(), expected(rate, seconds)) << name << "." << port;
    }
  }
}

TEST(SimScenarios, MarsTraverseRunsEverySensorAtItsRate) {
  const auto s = run_summary("scenarios/mars-traverse.yaml", 3.0, "mars-traverse");
  expect_rates(s, 3.0);
  const auto& c = s["components"];
  for (const char* name : {"rover", "laser_front", "lidar", "odometry", "imu", "sun_sensor"}) {
    EXPECT_TRUE(c.contains(name)) << name;
  }
  EXPECT_EQ(c["rover"]["type"], "sim.rover");
  EXPECT_EQ(c["lidar"]["report"]["beams_per_scan"], 16 * 900);
  EXPECT_GT(c["lidar"]["report"]["return_fraction"].get<double>(), 0.2);
  EXPECT_GT(c["laser_front"]["report"]["returns"].get<double>(), 0.0);
  EXPECT_GE(c["rover"]["report"]["path_length_m"].get<double>(), 300.0);
  EXPECT_NEAR(c["rover"]["report"]["wheel_travel_m"].get<double>(), 1.5, 0.05);  // 3 s at 0.5 m/s
  EXPECT_GT(s["real_time_factor"].get<double>(), 0.0);
}

TEST(SimScenarios, ForestRunsEverySensorAtItsRate) {
  const auto s = run_summary("scenarios/forest.yaml", 3.0, "forest");
  expect_rates(s, 3.0);
  const auto& c = s["components"];
  for (const char* name : {"harvester", "laser_front", "laser_rear", "gps", "compass"}) {
    EXPECT_TRUE(c.contains(name)) << name;
  }
  EXPECT_GT(c["laser_front"]["report"]["returns"].get<double>(), 0.0);
}

// The tree detectors on both forest lasers (realistic scans: 1 cm range noise), scored against the
// truth catalogue (a trunk counts as in view with >= 4 ideal beams on it). Measured over 600 s
// (seed 7): precision 0.999 / 1.000, recall 0.905 / 0.904 (front / rear), position RMSE 32 mm,
// diameter RMSE 48 mm (on ideal scans: recall 0.996, 0.1 mm, 4 mm). The thresholds leave a margin.
TEST(SimScenarios, ForestTreeDetectorsFindTheTrunksInView) {
  const auto s = run_summary("scenarios/forest.yaml", 10.0, "forest-trees");
  ASSERT_TRUE(s.contains("metrics"));
  const auto& m = s["metrics"];
  for (const std::string side : {"front", "rear"}) {
    const std::string p = "score_trees_" + side + "_";
    ASSERT_TRUE(m.contains(p + "precision_tree") && m[p + "precision_tree"].is_number()) << m.dump();
    EXPECT_GT(m[p + "precision_tree"].get<double>(), 0.97) << side;
    EXPECT_GT(m[p + "recall_tree"].get<double>(), 0.85) << side;
    EXPECT_LT(m[p + "position_rmse_tree_m"].get<double>(), 0.05) << side;
    EXPECT_LT(m[p + "diameter_rmse_tree_m"].get<double>(), 0.07) << side;
    const auto& counts = s["components"]["score_trees_" + side]["report"]["classes"]["tree"];
    EXPECT_GT(counts["true_positives"].get<int>(), 1000) << side;  // ~50 trunks per scan, 101 scans
  }
}

// The rock detector on the Mars lidar (rocks at least 0.2 m high, the map's size), scored against
// the catalogue (rocks >= 0.5 m within 20 m with >= 4 ideal hits >= 0.2 m above their base).
// Measured over 60 s (seed 42): precision 0.987, recall 0.58, position RMSE 0.16 m, diameter RMSE
// 0.25 m. (Before, at 0.1 m and scored on rocks >= 0.3 m: 0.989, 0.55, 0.10 m, 0.19 m over 20 s.)
TEST(SimScenarios, MarsRockDetectorIsPreciseAndFindsHalfTheRocksInView) {
  const auto s = run_summary("scenarios/mars-traverse.yaml", 20.0, "mars-rocks");
  const auto& m = s["metrics"];
  ASSERT_TRUE(m.contains("score_rocks_lidar_precision_rock") && m["score_rocks_lidar_precision_rock"].is_number())
      << m.dump();
  EXPECT_GT(m["score_rocks_lidar_precision_rock"].get<double>(), 0.95);
  EXPECT_GT(m["score_rocks_lidar_recall_rock"].get<double>(), 0.45);
  EXPECT_LT(m["score_rocks_lidar_position_rmse_rock_m"].get<double>(), 0.2);
  EXPECT_LT(m["score_rocks_lidar_diameter_rmse_rock_m"].get<double>(), 0.3);
}

// The stereo rover's rock detector with the image error models on (shot and read noise, defocus,
// JPEG), over the first 30 s (31 pairs): measured precision 1.0, recall 0.78, position RMSE 0.11 m
// (the whole 800 s run is in docs/camera.md). The report shows the detector's first pair.
TEST(SimScenarios, MarsStereoRockDetectorFindsTheMapRocksInView) {
  const fs::path out = scratch("mars-stereo");
  const Result r = vtb("run " + source("scenarios/mars-stereo.yaml") + " --quiet --duration 30 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(out / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  const auto& m = s["metrics"];
  ASSERT_TRUE(m.contains("score_rocks_precision_rock") && m["score_rocks_precision_rock"].is_number()) << m.dump();
  EXPECT_GE(m["score_rocks_precision_rock"].get<double>(), 0.8);
  EXPECT_GE(m["score_rocks_recall_rock"].get<double>(), 0.6);
  EXPECT_LT(m["score_rocks_position_rmse_rock_m"].get<double>(), 0.2);
  // The stereo VO on the same pairs: every pair after the first tracked, drift within the issue's
  // 2 % and 0.01 deg/m (measured over these 30 s: see docs/visual-odometry.md).
  EXPECT_EQ(s["components"]["vo"]["report"]["lost"], 0);
  EXPECT_EQ(s["components"]["vo"]["report"]["tracked"], 30);
  ASSERT_TRUE(m["vo_translation_drift_pct"].is_number()) << m.dump();
  EXPECT_LT(m["vo_translation_drift_pct"].get<double>(), 2.0);
  EXPECT_LT(m["vo_rotation_drift_deg_per_m"].get<double>(), 0.01);
  const auto& bands = s["components"]["score_rocks"]["report"]["classes"]["rock"]["range_bands"];
  ASSERT_EQ(bands.size(), 3U) << bands.dump();
  // The snapshot of the first pair beside the trace (a JPEG), and in the report.
  std::ifstream jpeg(out / "snapshot-rocks-0.jpg", std::ios::binary);
  ASSERT_TRUE(jpeg.good());
  EXPECT_EQ(jpeg.get(), 0xFF);
  EXPECT_EQ(jpeg.get(), 0xD8);
  std::stringstream report;
  report << std::ifstream(out / "report.html").rdbuf();
  EXPECT_NE(report.str().find("Stereo detections"), std::string::npos);
  EXPECT_NE(report.str().find("data:image/jpeg;base64,/9j/"), std::string::npos);
}

// The whole forest chain: noisy scans -> tree detectors -> Visual GPS against the aerial map
// (sigma 0.5 m), initialized over the whole stand (heading from the compass). Measured (seed 7):
// converged after 0.9 s, ATE RMSE 0.093 m over 600 s, 0.10 m over 30 s; max 0.28 m. Target: ATE
// <= 0.20 m, convergence within 5 s.
TEST(SimScenarios, ForestVisualGpsConvergesOverTheWholeStandAndTracks) {
  const auto s = run_summary("scenarios/forest.yaml", 30.0, "forest-vgps");
  const auto& m = s["metrics"];
  ASSERT_TRUE(m.contains("ate_rmse_m") && m["ate_rmse_m"].is_number()) << m.dump();
  EXPECT_LE(m["convergence_time_s"].get<double>(), 5.0);
  EXPECT_LE(m["ate_rmse_m"].get<double>(), 0.20);
  EXPECT_LE(m["max_error_m"].get<double>(), 0.6);
  EXPECT_GE(m["converged_fraction"].get<double>(), 0.9);
  EXPECT_EQ(s["components"]["visual_gps"]["report"]["init"], "uniform+compass");
}

// The Mars chain: lidar -> rock detector -> Visual GPS against the orbital rock map (rocks >=
// 0.5 m), from the traverse's last known pose (2 m, 0.1 rad), fixes only when the evidence says
// converged. Measured (seed 42): ATE RMSE 0.28 m over the whole traverse (723.7 s), max 0.80 m,
// converged 80 % of the time; over these 60 s 0.36 m, 0.72 m, 70 % (the matched rocks' mean NIS
// at the truth is often above the forest-calibrated 3). Target: ATE <= 0.5 m; never converged on
// a wrong pose.
TEST(SimScenarios, MarsVisualGpsTracksTheTraverseOnRocks) {
  const auto s = run_summary("scenarios/mars-traverse.yaml", 60.0, "mars-vgps");
  const auto& m = s["metrics"];
  ASSERT_TRUE(m.contains("ate_rmse_m") && m["ate_rmse_m"].is_number()) << m.dump();
  EXPECT_LE(m["ate_rmse_m"].get<double>(), 0.5);
  EXPECT_LE(m["max_error_m"].get<double>(), 1.0);
  EXPECT_GE(m["converged_fraction"].get<double>(), 0.6);
  EXPECT_EQ(m["wrong_converged_s"].get<double>(), 0.0);
}

TEST(SimScenarios, SameSeedSameTruth) {
  const auto a = run_summary("scenarios/mars-traverse.yaml", 1.0, "mars-a");
  const auto b = run_summary("scenarios/mars-traverse.yaml", 1.0, "mars-b");
  EXPECT_EQ(a["components"]["rover"]["report"], b["components"]["rover"]["report"]);
  EXPECT_EQ(a["components"]["lidar"]["report"], b["components"]["lidar"]["report"]);
}

TEST(SimScenarios, WorldExportWritesTheCatalogue) {
  const fs::path out = scratch("world-export");
  fs::create_directories(out);
  const Result csv = vtb("world export " + source("scenarios/forest.yaml") + " -o " + (out / "trees.csv").string());
  ASSERT_EQ(csv.status, 0) << csv.output;
  std::ifstream in(out / "trees.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("id,class,x,y,z", 0), 0u) << header;
  std::size_t lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_GT(lines, 3000u);
  const Result geo = vtb("world export " + source("scenarios/forest.yaml") + " -o " + (out / "trees.geojson").string() +
                         " --set world.forest.size_x_m=60 --set world.forest.size_y_m=60");
  ASSERT_EQ(geo.status, 0) << geo.output;
  const auto j = nlohmann::json::parse(std::ifstream(out / "trees.geojson"));
  EXPECT_EQ(j["type"], "FeatureCollection");
  EXPECT_GT(j["features"].size(), 100u);
  EXPECT_LT(j["features"].size(), lines);
  const Result bad = vtb("world export " + source("scenarios/forest.yaml") + " -o " + (out / "x.txt").string());
  EXPECT_EQ(bad.status, 2) << bad.output;
}

TEST(SimScenarios, WorldExportGeoJsonHasLongitudeLatitudeAboutTheGeodeticOrigin) {
  // The forest with a record section that places the map origin in Finland (on Earth's sphere).
  const fs::path out = scratch("world-export-geo");
  fs::create_directories(out);
  std::ifstream in(source("scenarios/forest.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text += "\nrecord:\n  file: r.mcap\n  geodetic_origin: {latitude_deg: 60.2, longitude_deg: 24.9, radius_m: 6371000}\n";
  std::ofstream(out / "forest-fi.yaml") << text;
  const Result geo = vtb("world export " + (out / "forest-fi.yaml").string() + " -o " + (out / "trees.geojson").string() +
                         " --set world.forest.size_x_m=60 --set world.forest.size_y_m=60");
  ASSERT_EQ(geo.status, 0) << geo.output;
  const auto j = nlohmann::json::parse(std::ifstream(out / "trees.geojson"));
  ASSERT_GT(j["features"].size(), 100u);
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  const double cos_lat = std::cos(60.2 / kDeg);
  for (const auto& f : j["features"]) {
    const auto& p = f["properties"];
    const auto& c = f["geometry"]["coordinates"];
    const double x = p["x_m"].get<double>();
    const double y = p["y_m"].get<double>();
    ASSERT_NEAR(c[0].get<double>(), 24.9 + x / (6371000.0 * cos_lat) * kDeg, 1e-9) << f.dump();
    ASSERT_NEAR(c[1].get<double>(), 60.2 + y / 6371000.0 * kDeg, 1e-9) << f.dump();
    ASSERT_DOUBLE_EQ(c[2].get<double>(), p["z_m"].get<double>());
  }
}

struct BadCase {
  const char* file;
  int line;
  const char* needle;
};

class BadSimScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadSimScenario, ExitsWithStatus2AndNamesTheLine) {
  const BadCase c = GetParam();
  const fs::path out = scratch(std::string("bad-") + c.file);
  const Result r = vtb("run " + source(std::string("tests/fixtures/bad/") + c.file) + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(std::string(c.file) + ":" + std::to_string(c.line) + ":"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(c.needle), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one clear message:\n" << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_EQ(vtb("validate " + source(std::string("tests/fixtures/bad/") + c.file)).status, 2);
}

INSTANTIATE_TEST_SUITE_P(
    Sim, BadSimScenario,
    ::testing::Values(BadCase{"path_off_terrain.yaml", 11, "the path leaves the terrain"},
                      BadCase{"sensor_in_ground.yaml", 9, "inside the ground"},
                      BadCase{"zero_beams.yaml", 11, "outside its valid range"},
                      BadCase{"zero_sensor_rate.yaml", 10, "outside its valid range"},
                      BadCase{"dem_window_outside.yaml", 7, "outside the raster"}),
    [](const auto& param_info) {
      std::string name = param_info.param.file;
      return name.substr(0, name.find('.'));
    });

}  // namespace
