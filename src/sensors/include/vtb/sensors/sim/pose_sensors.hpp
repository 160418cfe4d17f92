#pragma once
// Ideal sensors of the pose itself: GPS fix (antenna position), compass heading, sun direction,
// inclination.

#include "vtb/sensors/sim/mounted.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::sim {

/// sim.gps: the antenna's true position in the map (world) frame, status "fix", zero covariance.
class GpsSensor final : public MountedSensor {
 public:
  explicit GpsSensor(const ComponentContext& ctx);
  void tick(TimeNs now) override;

 private:
  Output<GpsFix>& fix_ = output<GpsFix>("fix", "position fix in the map frame", "world");
  Param<bool>& heading_ = param<bool>("with_heading", false).doc("also report the antenna frame's heading (dual-antenna receiver)");
};

/// sim.compass: heading of the sensor's x axis in the map frame, counter-clockwise from east.
class CompassSensor final : public MountedSensor {
 public:
  explicit CompassSensor(const ComponentContext& ctx);
  void tick(TimeNs now) override;

 private:
  Output<CompassHeading>& heading_ = output<CompassHeading>("heading", "heading in the map frame", "world");
};

/// sim.sun_sensor: the sun direction in the sensor frame when the sun is above the horizon,
/// within the field of view around the sensor's +z axis and (optionally) not hidden by terrain or objects.
class SunSensor final : public MountedSensor {
 public:
  explicit SunSensor(const ComponentContext& ctx);
  void configure() override;
  void tick(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  Output<SunDirection>& sun_ = output<SunDirection>("sun", "sun direction (unit vector) in the sensor frame");
  SunParams sun_params_ = declare_sun();
  Param<double>& fov_ = param<double>("fov_half_angle_rad", 1.0471975511965976).unit("rad").range(0.0, 3.141592653589793)
                            .doc("half-angle of the field of view around the sensor's z axis");
  Param<bool>& occlusion_ = param<bool>("check_occlusion", true).doc("the terrain and objects can hide the sun");
  Vec3 sun_world_ = Vec3::UnitZ();
  std::uint64_t visible_ = 0;
  std::uint64_t samples_ = 0;
};

/// sim.inclinometer: roll and pitch of the sensor frame with respect to gravity.
class Inclinometer final : public MountedSensor {
 public:
  explicit Inclinometer(const ComponentContext& ctx);
  void tick(TimeNs now) override;

 private:
  Output<Inclination>& inclination_ = output<Inclination>("inclination", "roll and pitch of the sensor frame");
};

/// Adds the sim.* sensor components (called by register_sensor_types).
void register_sim_sensors(Registry& registry);

}  // namespace vtb::sim
