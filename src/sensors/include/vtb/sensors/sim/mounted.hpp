#pragma once
// The base of the ideal simulated sensors that sit on the rover: a mount pose on the base frame
// (x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad; roll-pitch-yaw = rotations about x, y, z applied
// as R = Rz(yaw) Ry(pitch) Rx(roll)) and a passive input `truth` carrying the base's true pose
// (connect rover.truth; the `robot` section does it automatically). The sensor reads the newest
// truth sample when it runs, so it works the same on a live rover and on a replayed truth stream.
//
// The mount is declared once, here: the sensor's samples are in the frame named after the
// component, which it declares as a child of base_link at T_base_sensor (vtb/board/frames.hpp).
// Consumers (detectors, scores, the recording's transform tree) look it up by the sample's frame.

#include <optional>

#include "vtb/board/component.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb::world {
class World;
}

namespace vtb::sim {

/// T_base_sensor from a mount (x, y, z, roll, pitch, yaw).
[[nodiscard]] Isometry3 mount_transform(double x, double y, double z, double roll, double pitch, double yaw);

class MountedSensor : public Component {
 public:
  /// `default_rate_hz` and the default mount height `default_z_m` differ per sensor.
  MountedSensor(const ComponentContext& ctx, double default_rate_hz, double default_z_m);

  /// Builds the mount transform and checks it against the terrain at the rover's start (a sensor
  /// inside the ground is an InputError). Derived classes call it first.
  void configure() override;
  /// Checks that `truth` is connected.
  void start(TimeNs start_time) override;

  [[nodiscard]] const Isometry3& T_base_sensor() const { return T_base_sensor_; }

 protected:
  /// T_world_sensor from the newest truth sample; nullopt before the first.
  [[nodiscard]] std::optional<Isometry3> sensor_pose();
  /// The world resource, or nullptr.
  [[nodiscard]] const world::World* world() const;
  /// Throws InputError unless the scenario has a world.
  [[nodiscard]] const world::World& require_world() const;
  /// A sensor's own sun: sun_azimuth_rad (clockwise from north) and sun_elevation_rad.
  struct SunParams {
    Param<double>& azimuth_rad;
    Param<double>& elevation_rad;
  };
  /// Declares the two parameters (for the sensors that see the sun: cameras, the sun sensor).
  SunParams declare_sun();
  /// The direction towards the sun in the world frame: the world's sun (world.sun) unless the
  /// scenario gives this sensor's own azimuth or elevation; without either, those parameters'
  /// defaults.
  [[nodiscard]] Vec3 sun_direction(const SunParams& sun) const;

  Input<Pose3DWithCovariance>& truth_ = input<Pose3DWithCovariance>(
      "truth", InputKind::kPassive, "true pose of the rover base in the world frame (connect rover.truth)", 1024);

 private:
  Param<double>& x_;
  Param<double>& y_;
  Param<double>& z_;
  Param<double>& roll_;
  Param<double>& pitch_;
  Param<double>& yaw_;
  Isometry3 T_base_sensor_ = Isometry3::Identity();
};

}  // namespace vtb::sim
