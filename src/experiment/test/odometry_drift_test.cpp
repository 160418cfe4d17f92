// experiment.odometry_drift: the KITTI-style drift of known errors (a scale error, a yaw-rate
// bias), and the component pairing an odometry's pose with a faster truth on a board.

#include "vtb/experiment/odometry_drift.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "vtb/board/board.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/experiment/register.hpp"

namespace vtb::experiment {
namespace {

/// A straight drive along x at 1 m per step, optionally turning `yaw_per_step`.
std::vector<Isometry3> drive(std::size_t n, double scale = 1.0, double yaw_per_step = 0.0) {
  std::vector<Isometry3> poses{Isometry3::Identity()};
  Isometry3 step = Isometry3::Identity();
  step.translation() = Vec3(scale, 0.0, 0.0);
  step.linear() = Eigen::AngleAxisd(yaw_per_step, Vec3::UnitZ()).toRotationMatrix();
  while (poses.size() < n) poses.push_back(poses.back() * step);
  return poses;
}

TEST(OdometryDrift, AScaleErrorIsItsPercentageAndARotationBiasItsRate) {
  const auto truth = drive(101);
  const OdometryDrift exact = odometry_drift(truth, truth, {10.0, 50.0});
  EXPECT_NEAR(exact.translation_pct, 0.0, 1e-9);
  EXPECT_NEAR(exact.distance_m, 100.0, 1e-9);
  EXPECT_EQ(exact.segments, 91U + 51U);  // starts 0..90 for 10 m, 0..50 for 50 m
  // 2 % too long: 2 % drift on every segment, the per-frame error 0.02 m.
  const OdometryDrift scaled = odometry_drift(drive(101, 1.02), truth, {10.0, 50.0});
  EXPECT_NEAR(scaled.translation_pct, 2.0, 1e-9);
  EXPECT_NEAR(scaled.rotation_deg_per_m, 0.0, 1e-9);
  EXPECT_NEAR(scaled.rpe_translation_rmse_m, 0.02, 1e-9);
  // A yaw bias of 0.01 deg per metre: exactly that rotation drift.
  const OdometryDrift turned = odometry_drift(drive(101, 1.0, 0.01 * std::numbers::pi / 180.0), truth, {10.0});
  EXPECT_NEAR(turned.rotation_deg_per_m, 0.01, 1e-9);
  EXPECT_NEAR(turned.rpe_rotation_rmse_deg, 0.01, 1e-9);
  // Too short for any segment: no segments.
  EXPECT_EQ(odometry_drift(drive(5), drive(5), {10.0}).segments, 0U);
}

Pose3DWithCovariance pose_at(double x) {
  Pose3DWithCovariance p;
  p.position = {x, 0.0, 0.0};
  return p;
}

/// Truth at 100 Hz at 2 m/s; the odometry at 5 Hz, 3 % too long and starting at 7 m in a frame of
/// its own (only relative poses count).
class Drive final : public Component {
 public:
  explicit Drive(const ComponentContext& ctx) : Component(ctx) { periodic(100.0); }
  void tick(TimeNs now) override {
    const double x = 2.0 * ns_to_seconds(now);
    truth_.publish(now, pose_at(x));
    if (ticks_++ % 20 == 0) odometry_.publish(now, pose_at(-7.0 + 1.03 * x));
  }
  Output<Pose3DWithCovariance>& truth_ = output<Pose3DWithCovariance>("truth", "truth", "world");
  Output<Pose3DWithCovariance>& odometry_ = output<Pose3DWithCovariance>("odometry", "odometry", "vo_odom");
  std::uint64_t ticks_ = 0;
};

TEST(OdometryDriftComponent, PairsWithTheTruthAtItsStampAndReportsTheMetrics) {
  Registry r;
  register_board_types(r);
  register_experiment_types(r);
  r.add_component<Drive>("test.drive", ComponentKind::kUtility, "a straight drive");
  const Scenario s = parse_scenario("seed: 1\nduration: 60\ncomponents:\n  - name: drive\n    type: test.drive\n"
                                    "  - name: drift\n    type: experiment.odometry_drift\n"
                                    "    params: {segment_lengths_m: [10, 50]}\n"
                                    "connections:\n  - drive.truth -> drift.truth\n  - drive.odometry -> drift.estimate\n",
                                    "drift.yaml");
  Board board(s, r);
  SchedulerOptions options;
  options.duration = seconds_to_ns(60.0);
  (void)Scheduler(board, options).run();
  const nlohmann::json m = board.get("drift").report()["metrics"];
  EXPECT_NEAR(m["vo_translation_drift_pct"].get<double>(), 3.0, 1e-6);
  EXPECT_NEAR(m["vo_rotation_drift_deg_per_m"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(m["vo_distance_m"].get<double>(), 120.0, 1e-6);
  EXPECT_EQ(m["vo_frames"], 301);
  EXPECT_EQ(board.get("drift").report()["unpaired_estimates"], 0);
  // Bad lengths are errors.
  const Scenario bad = parse_scenario("seed: 1\nduration: 1\ncomponents:\n  - name: drift\n    type: experiment.odometry_drift\n"
                                      "    params: {segment_lengths_m: []}\n",
                                      "bad.yaml");
  EXPECT_THROW({ Board b(bad, r); }, InputError);
}

}  // namespace
}  // namespace vtb::experiment
