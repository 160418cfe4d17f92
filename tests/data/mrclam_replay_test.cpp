// MRCLAM through the board: `vtb import mrclam` of a robot, `vtb replay` with scenarios/mrclam.yaml
// (or mrclam-anonymous.yaml) recording the Visual GPS output, and the errors of that output against
// the recording's Vicon truth (truth.pose, interpolated to each fix's time, fixes inside Vicon gaps
// over 0.3 s skipped), counted from the first converged fix as mrclam_eval counts them.
// Skipped when the data is absent. Test names start with "Mrclam." so that the ASan preset leaves
// them out (minutes under ASan).
//
// MrclamTable.AllRobots prints the table for robots 1-5 in both modes; it runs only with
// VTB_MRCLAM_TABLE=1 (a measurement, not a check):
//   VTB_MRCLAM_TABLE=1 build/release/tests/mrclam_replay_test --gtest_filter=MrclamTable.*

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "../support/run_vtb.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/geometry.hpp"
#include "vtb/localization/visual_gps_component.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/record/recording.hpp"
#include "vtb/sensors/types.hpp"

namespace {

namespace fs = std::filesystem;
using vtb::Pose2;

fs::path dataset_dir() {
  const char* env = std::getenv("VTB_DATA_DIR");
  const fs::path root = env != nullptr && *env != '\0' ? fs::path(env) : fs::path(VTB_SOURCE_DIR).parent_path() / "shared" / "data";
  return root / "mrclam" / "MRCLAM_Dataset6";
}

vtb::Registry registry() {
  vtb::Registry r;
  vtb::register_board_types(r);
  r.add_payload<vtb::Odometry>();
  r.add_payload<vtb::GpsFix>();
  r.add_payload<vtb::LandmarkObservations>();
  r.add_payload<vtb::FilterStatistics>();
  vtb::localization::register_localization_types(r);
  return r;
}

struct TruthPoint {
  double t;
  Pose2 pose;
};

struct Score {
  bool converged = false;
  double convergence_time_s = 0.0;  // since the first odometry sample
  double rmse_m = 0.0, median_m = 0.0, max_m = 0.0, heading_rmse_rad = 0.0;
  std::size_t samples = 0;
};

// Errors of the fixes in `run` against truth.pose in `imported`.
Score score(const fs::path& imported, const fs::path& run) {
  const vtb::Registry reg = registry();
  std::vector<TruthPoint> truth;
  double t_odometry = -1.0;
  {
    vtb::record::RecordingReader reader(imported, reg);
    auto cursor = reader.samples({"truth.pose", "odometry.odom"});
    while (auto s = cursor.next()) {
      const double t = static_cast<double>(s->sample.stamp) * 1e-9;
      if (reader.topics()[s->topic].topic == "odometry.odom") {
        if (t_odometry < 0.0) t_odometry = t;
        continue;
      }
      const auto& p = *std::static_pointer_cast<const vtb::Pose3DWithCovariance>(s->sample.payload);
      const double theta = 2.0 * std::atan2(p.orientation[3], p.orientation[0]);
      truth.push_back({t, Pose2{p.position[0], p.position[1], vtb::wrap_angle(theta)}});
    }
  }
  std::stable_sort(truth.begin(), truth.end(), [](const TruthPoint& a, const TruthPoint& b) { return a.t < b.t; });
  Score sc;
  std::vector<double> errors;
  double h2 = 0.0;
  vtb::record::RecordingReader reader(run, reg);
  auto cursor = reader.samples({"vgps.fix"});
  while (auto s = cursor.next()) {
    const auto& f = *std::static_pointer_cast<const vtb::GpsFix>(s->sample.payload);
    const double t = static_cast<double>(s->sample.stamp) * 1e-9;
    if (!sc.converged) {
      if (f.status != vtb::GpsFix::Status::kEstimate) continue;
      sc.converged = true;
      sc.convergence_time_s = t - t_odometry;
    }
    auto it = std::lower_bound(truth.begin(), truth.end(), t, [](const TruthPoint& g, double v) { return g.t < v; });
    if (it == truth.begin() || it == truth.end()) continue;
    const TruthPoint& b = *it;
    const TruthPoint& a = *(it - 1);
    if (b.t - a.t > 0.3) continue;
    const double u = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
    const double x = a.pose.x + u * (b.pose.x - a.pose.x);
    const double y = a.pose.y + u * (b.pose.y - a.pose.y);
    const double th = vtb::wrap_angle(a.pose.theta + u * vtb::wrap_angle(b.pose.theta - a.pose.theta));
    errors.push_back(std::hypot(f.position[0] - x, f.position[1] - y));
    const double dh = vtb::wrap_angle(f.heading_rad - th);
    h2 += dh * dh;
  }
  sc.samples = errors.size();
  if (!errors.empty()) {
    double s2 = 0.0;
    for (double e : errors) s2 += e * e;
    sc.rmse_m = std::sqrt(s2 / static_cast<double>(errors.size()));
    sc.heading_rmse_rad = std::sqrt(h2 / static_cast<double>(errors.size()));
    std::sort(errors.begin(), errors.end());
    sc.median_m = errors[errors.size() / 2];
    sc.max_m = errors.back();
  }
  return sc;
}

// Imports robot `robot` (once per directory) and replays it with `scenario`; returns the score.
Score replay(int robot, const std::string& scenario, const std::string& extra = {}) {
  const fs::path dir = fs::path(VTB_BINARY_DIR) / "test-output" / "mrclam-replay";
  fs::create_directories(dir);
  const fs::path imported = dir / fmt::format("robot{}.mcap", robot);
  const auto imp = vtb::test::vtb(fmt::format("import mrclam {} --robot {} -o {} -q", dataset_dir().string(), robot,
                                              imported.string()));
  EXPECT_EQ(imp.status, 0) << imp.output;
  const std::string stem = fs::path(scenario).stem().string();
  const fs::path out = dir / fmt::format("{}-r{}", stem, robot);
  const fs::path run = dir / fmt::format("{}-r{}-run.mcap", stem, robot);
  const auto rep = vtb::test::vtb(fmt::format("replay {} --scenario {}/scenarios/{} --out {} --record {} {}",
                                              imported.string(), VTB_SOURCE_DIR, scenario, out.string(), run.string(),
                                              extra));
  EXPECT_EQ(rep.status, 0) << rep.output;
  if (rep.status != 0) return {};
  return score(imported, run);
}

TEST(Mrclam, ReplayRobot1KnownIdentities) {
  if (!fs::exists(dataset_dir() / "Robot1_Odometry.dat")) GTEST_SKIP() << "MRCLAM data not found at " << dataset_dir();
  const Score s = replay(1, "mrclam.yaml");
  ASSERT_TRUE(s.converged);
  // mrclam_eval robot 1, identities known (seed 1, errors every 0.1 s and at every update):
  // RMSE 0.162 m, median 0.102 m, converged at 5.4 s. Through the board (the component's own
  // seed, errors at the fixes = one per update) measured RMSE 0.138 m, median 0.096 m, converged
  // at 5.4 s. Margin: mrclam_eval's RMSE + 0.05 m (a broken chain - wrong frame, no prediction,
  // wrong identities - gives metres).
  EXPECT_LT(s.convergence_time_s, 30.0);
  EXPECT_LT(s.rmse_m, 0.162 + 0.05);
  EXPECT_LT(s.median_m, 0.102 + 0.05);
  EXPECT_GT(s.samples, 500u);
  RecordProperty("rmse_m", std::to_string(s.rmse_m));
  RecordProperty("convergence_time_s", std::to_string(s.convergence_time_s));
}

TEST(MrclamTable, AllRobots) {
  const char* on = std::getenv("VTB_MRCLAM_TABLE");
  if (on == nullptr || std::string(on) != "1") GTEST_SKIP() << "a measurement: set VTB_MRCLAM_TABLE=1";
  if (!fs::exists(dataset_dir() / "Robot1_Odometry.dat")) GTEST_SKIP() << "MRCLAM data not found at " << dataset_dir();
  const char* extra = std::getenv("VTB_MRCLAM_EXTRA");  // e.g. "--set vgps.publish_on_odometry=true"
  std::string table =
      "| identities | robot | RMSE [m] | median [m] | max [m] | heading RMSE [rad] | converged at [s] | samples |\n"
      "|---|---|---|---|---|---|---|---|\n";
  for (const char* scenario : {"mrclam.yaml", "mrclam-anonymous.yaml"}) {
    for (int robot = 1; robot <= 5; ++robot) {
      const Score s = replay(robot, scenario, extra != nullptr ? extra : "");
      const char* mode = std::string(scenario) == "mrclam.yaml" ? "known" : "hidden";
      std::string line;
      if (s.converged) {
        line = fmt::format("| {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.1f} | {} |\n", mode, robot, s.rmse_m,
                             s.median_m, s.max_m, s.heading_rmse_rad, s.convergence_time_s, s.samples);
      } else {
        line = fmt::format("| {} | {} | - | - | - | - | not converged | 0 |\n", mode, robot);
      }
      std::fprintf(stderr, "%s", line.c_str());
      table += line;
    }
  }
  std::printf("%s", table.c_str());
}

}  // namespace
