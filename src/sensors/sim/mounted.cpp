#include "vtb/sensors/sim/mounted.hpp"

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/robot/rover_component.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {

Isometry3 mount_transform(double x, double y, double z, double roll, double pitch, double yaw) {
  Isometry3 T = Isometry3::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                Eigen::AngleAxisd(roll, Vec3::UnitX()))
                   .toRotationMatrix();
  T.translation() = Vec3(x, y, z);
  return T;
}

MountedSensor::MountedSensor(const ComponentContext& ctx, double default_rate_hz, double default_z_m)
    : Component(ctx),
      x_(param<double>("x_m", 0.0).unit("m").range(-100.0, 100.0).doc("mount position on the base frame, forward")),
      y_(param<double>("y_m", 0.0).unit("m").range(-100.0, 100.0).doc("mount position, left")),
      z_(param<double>("z_m", default_z_m).unit("m").range(-100.0, 100.0).doc("mount position, up (the base frame is at the wheel contacts)")),
      roll_(param<double>("roll_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("mount rotation about x")),
      pitch_(param<double>("pitch_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("mount rotation about y (positive: looks down)")),
      yaw_(param<double>("yaw_rad", 0.0).unit("rad").range(-6.3, 6.3).doc("mount rotation about z (positive: looks left)")) {
  periodic(default_rate_hz, 1e5);
  truth_.set_source_role(OutputRole::kGroundTruth);
}

const world::World* MountedSensor::world() const {
  return resources() != nullptr ? resources()->find<const world::World>() : nullptr;
}

const world::World& MountedSensor::require_world() const {
  const world::World* w = world();
  if (w == nullptr) throw InputError("this sensor needs a world", std::nullopt, "add a 'world' section to the scenario");
  return *w;
}

MountedSensor::SunParams MountedSensor::declare_sun() {
  return SunParams{param<double>("sun_azimuth_rad", 2.356194490192345)
                       .unit("rad")
                       .range(-6.283185307179586, 6.283185307179586)
                       .doc("sun azimuth, clockwise from north (map +y); without it (and sun_elevation_rad) the world's "
                            "sun (world.sun) when there is one"),
                   param<double>("sun_elevation_rad", 0.6981317007977318)
                       .unit("rad")
                       .range(-1.5707963267948966, 1.5707963267948966)
                       .doc("sun elevation above the horizon; see sun_azimuth_rad")};
}

Vec3 MountedSensor::sun_direction(const SunParams& sun) const {
  const world::World* w = world();
  if (!sun.azimuth_rad.given() && !sun.elevation_rad.given() && w != nullptr && w->sun()) return w->sun()->direction();
  return world::Sun{sun.azimuth_rad.value(), sun.elevation_rad.value()}.direction();
}

void MountedSensor::configure() {
  T_base_sensor_ = mount_transform(x_.value(), y_.value(), z_.value(), roll_.value(), pitch_.value(), yaw_.value());
  declare_frame(name(), kBaseLinkFrame, T_base_sensor_);
  const world::World* w = world();
  const auto* rover = resources() != nullptr ? resources()->find<const robot::RoverStart>() : nullptr;
  if (w == nullptr || rover == nullptr) return;
  const Vec3 p = rover->T_world_base * T_base_sensor_.translation();
  if (!w->contains(p.x(), p.y())) return;
  const double ground = w->height_at(p.x(), p.y());
  if (p.z() <= ground) {
    throw InputError(fmt::format("the mount (x_m {}, y_m {}, z_m {}) puts the sensor {:.3f} m inside the ground at the "
                                 "rover's start pose",
                                 x_.value(), y_.value(), z_.value(), ground - p.z()),
                     std::nullopt, "raise z_m: the base frame lies at the wheel contacts");
  }
}

void MountedSensor::start(TimeNs) {
  if (!truth_.connected()) {
    throw InputError(fmt::format("sensor '{}' ({}) has no pose: its input 'truth' is not connected", name(), type()),
                     std::nullopt, fmt::format("add the connection 'rover.truth -> {}.truth' or a 'robot' section", name()));
  }
}

std::optional<Isometry3> MountedSensor::sensor_pose() {
  const auto sample = truth_.latest();
  if (!sample) return std::nullopt;
  return robot::to_isometry(sample->value()) * T_base_sensor_;
}

}  // namespace vtb::sim
