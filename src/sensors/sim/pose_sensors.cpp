#include "vtb/sensors/sim/pose_sensors.hpp"

#include <cmath>

#include "vtb/board/registry.hpp"
#include "vtb/sensors/sim/camera.hpp"
#include "vtb/sensors/sim/stereo_camera.hpp"
#include "vtb/sensors/sim/tof_camera.hpp"
#include "vtb/sensors/sim/laser.hpp"
#include "vtb/sensors/sim/motion.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {

GpsSensor::GpsSensor(const ComponentContext& ctx) : MountedSensor(ctx, 5.0, 1.5) {}

void GpsSensor::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  GpsFix fix;
  fix.status = GpsFix::Status::kFix;
  const Vec3 p = pose->translation();
  fix.position = {p.x(), p.y(), p.z()};
  if (heading_.value()) {
    fix.has_heading = true;
    fix.heading_rad = std::atan2(pose->linear()(1, 0), pose->linear()(0, 0));
  }
  fix_.publish(now, fix);
}

CompassSensor::CompassSensor(const ComponentContext& ctx) : MountedSensor(ctx, 10.0, 0.5) {}

void CompassSensor::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  heading_.publish(now, CompassHeading{std::atan2(pose->linear()(1, 0), pose->linear()(0, 0)), 0.0});
}

SunSensor::SunSensor(const ComponentContext& ctx) : MountedSensor(ctx, 1.0, 1.0) {}

void SunSensor::configure() {
  MountedSensor::configure();
  // Azimuth clockwise from north (+y), so east (+x) is pi/2.
  sun_world_ = sun_direction(sun_params_);
  if (occlusion_.value()) (void)require_world();
}

void SunSensor::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  ++samples_;
  SunDirection out;
  const Vec3 d = pose->linear().transpose() * sun_world_;
  bool visible = sun_world_.z() > 0.0 && std::acos(std::clamp(d.z(), -1.0, 1.0)) <= fov_.value();
  if (visible && occlusion_.value()) {
    world::Ray ray;
    ray.origin = pose->translation();
    ray.direction = sun_world_;
    ray.t_min = 1e-3;
    visible = !require_world().scene().occluded(ray);
  }
  if (visible) {
    out.visible = true;
    out.direction = {d.x(), d.y(), d.z()};
    ++visible_;
  }
  sun_.publish(now, out);
}

nlohmann::json SunSensor::report() const {
  return {{"samples", samples_}, {"visible", visible_}};
}

Inclinometer::Inclinometer(const ComponentContext& ctx) : MountedSensor(ctx, 10.0, 0.5) {}

void Inclinometer::tick(TimeNs now) {
  const auto pose = sensor_pose();
  if (!pose) return;
  const Mat3& R = pose->linear();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  inclination_.publish(now, Inclination{roll, pitch});
}

void register_sim_sensors(Registry& registry) {
  registry.add_component<Laser2D>(
      "sim.laser_2d", ComponentKind::kSimulatedSensor,
      "Ideal 2D laser scanner on the rover: beams spread over a field of view in the sensor's x-y plane, cast through "
      "the world's Embree scene. Each beam returns range, hit object id and class, surface reflectivity and incidence "
      "angle; no return nearer than min_range_m or beyond max_range_m.");
  registry.add_component<Laser3D>(
      "sim.laser_3d", ComponentKind::kSimulatedSensor,
      "Ideal 3D laser scanner: a multi-layer spinning pattern (layers x columns) or an arbitrary list of beam "
      "directions (a scanner with an adjustable pattern). Large scans are cast in parallel (oneTBB); per-beam data as "
      "sim.laser_2d.");
  registry.add_component<OdometrySensor>(
      "sim.odometry", ComponentKind::kSimulatedSensor,
      "Ideal wheel odometry: dead reckoning of the rover's wheel encoders (the commanded wheel motion), so blind to "
      "slip. Publishes the integrated planar pose, distance and velocities.");
  registry.add_component<ImuSensor>(
      "sim.imu", ComponentKind::kSimulatedSensor,
      "Ideal IMU: angular rate and specific force of its mount point in the IMU frame, from the rover's true motion "
      "(finite differences of the truth stream).");
  registry.add_component<GpsSensor>("sim.gps", ComponentKind::kSimulatedSensor,
                                    "Ideal GPS receiver: the antenna's true position in the map frame (status fix).");
  registry.add_component<CompassSensor>("sim.compass", ComponentKind::kSimulatedSensor,
                                        "Ideal compass: heading of the sensor's x axis in the map frame.");
  registry.add_component<SunSensor>(
      "sim.sun_sensor", ComponentKind::kSimulatedSensor,
      "Ideal sun sensor: the sun direction (from a configured azimuth and elevation) in the sensor frame, when it is "
      "in the field of view and not hidden by the terrain.");
  registry.add_component<Camera>(
      "sim.camera", ComponentKind::kSimulatedSensor,
      "Ideal pinhole camera on the rover: one ray per pixel through the world's Embree scene (oneTBB, deterministic), "
      "Lambertian shading under a configured sun (material albedo x per-class tint, ambient sky light, cast shadows), "
      "a sky colour where nothing is hit, optional distance haze and surface texture; mono8 or rgb8, and optionally a "
      "32FC1 depth image and a 32SC1 object-id image.");
  registry.add_component<StereoCamera>(
      "sim.stereo_camera", ComponentKind::kSimulatedSensor,
      "Calibrated stereo pair on one mount (baseline, intrinsics, radial-tangential distortion rendered ray by ray), "
      "both exposures at the same instant, shaded as sim.camera on procedurally textured surfaces; left and right "
      "images carry the intrinsics and distortion, the right camera's frame sits in the frame tree; truth depth and "
      "object ids of the left image.");
  registry.add_component<TofCamera>(
      "sim.tof_camera", ComponentKind::kSimulatedSensor,
      "Ideal time-of-flight depth camera (continuous-wave, as the PMD cameras): radial distance, amplitude of the "
      "modulated signal and intensity (with sun and sky light) per pixel, from the same rays as sim.camera; an emitter "
      "at the camera, Lambertian surfaces, cast shadows of the sun. No noise and no wrap-around: those are the "
      "error.tof_* models.");
  registry.add_component<Inclinometer>("sim.inclinometer", ComponentKind::kSimulatedSensor,
                                       "Ideal inclinometer: roll and pitch of the sensor frame with respect to gravity.");
}

}  // namespace vtb::sim
