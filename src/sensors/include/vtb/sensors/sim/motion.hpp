#pragma once
// Ideal motion sensors: wheel odometry (dead reckoning of the commanded wheel motion, so blind to
// slip) and an IMU (angular rate and specific force of its mount point, from the true motion).

#include <array>
#include <optional>

#include "vtb/robot/types.hpp"
#include "vtb/sensors/sim/mounted.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::sim {

/// sim.odometry: integrates every wheel-encoder sample (connect rover.wheels) with the
/// differential-drive model. The odometry frame coincides with the world frame at the start
/// (start_at_truth, reading `truth` once) or starts at the origin.
class OdometrySensor final : public Component {
 public:
  explicit OdometrySensor(const ComponentContext& ctx);
  void start(TimeNs start_time) override;
  void tick(TimeNs now) override;

 private:
  Input<WheelEncoders>& wheels_ = input<WheelEncoders>(
      "wheels", InputKind::kPassive, "wheel encoders (connect rover.wheels)", 4096);
  Input<Pose3DWithCovariance>& truth_ = input<Pose3DWithCovariance>(
      "truth", InputKind::kPassive, "true pose, read once for the start pose (connect rover.truth)", 4096);
  Output<Odometry>& odometry_ = output<Odometry>("odometry", "dead-reckoned pose and velocities", "odom");
  Param<bool>& start_at_truth_ = param<bool>("start_at_truth", true)
                                     .doc("the odometry frame is the world frame at the start (false: start at the origin)");
  Param<double>& track_ = param<double>("track_width_m", 0.0).unit("m").range(0.0, 100.0)
                              .doc("track width used for turning; 0: the rover's nominal one (from the encoders)");

  bool initialized_ = false;
  Pose2 pose_;
  double distance_m_ = 0.0;
  double last_left_ = 0.0;
  double last_right_ = 0.0;
  TimeNs last_stamp_ = 0;
  double v_ = 0.0;
  double omega_ = 0.0;
};

/// sim.imu: angular velocity and specific force (acceleration minus gravity) in the IMU frame,
/// from finite differences of the mount point's true motion over the last truth samples.
class ImuSensor final : public MountedSensor {
 public:
  explicit ImuSensor(const ComponentContext& ctx);
  void start(TimeNs start_time) override;
  void tick(TimeNs now) override;

 private:
  Output<ImuSample>& imu_ = output<ImuSample>("imu", "angular rate and specific force in the IMU frame");
  Param<double>& gravity_ = param<double>("gravity_mps2", 3.72076).unit("m/s^2").range(0.0, 100.0)
                                .doc("gravitational acceleration (Mars 3.72076, Earth 9.80665)");
  struct State {
    TimeNs stamp = 0;
    Isometry3 T_world_sensor = Isometry3::Identity();
  };
  std::array<State, 3> history_{};
  std::size_t count_ = 0;
};

}  // namespace vtb::sim
