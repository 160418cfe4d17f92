#include "vtb/sensors/sim/motion.hpp"

#include <fmt/format.h>

#include <cmath>

#include "vtb/core/error.hpp"
#include "vtb/robot/rover.hpp"
#include "vtb/robot/rover_component.hpp"

namespace vtb::sim {

namespace {
double yaw_of(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }
}  // namespace

OdometrySensor::OdometrySensor(const ComponentContext& ctx) : Component(ctx) {
  periodic(20.0, 1e5);
  truth_.set_source_role(OutputRole::kGroundTruth);
}

void OdometrySensor::start(TimeNs) {
  if (!wheels_.connected()) {
    throw InputError(fmt::format("odometry '{}' has no wheel encoders: its input 'wheels' is not connected", name()),
                     std::nullopt, fmt::format("add 'rover.wheels -> {}.wheels' or a 'robot' section", name()));
  }
  if (start_at_truth_.value() && !truth_.connected()) {
    throw InputError(fmt::format("odometry '{}' starts at the true pose but its input 'truth' is not connected", name()),
                     std::nullopt, "connect rover.truth, or set start_at_truth: false");
  }
  initialized_ = false;
  pose_ = Pose2{};
  distance_m_ = v_ = omega_ = 0.0;
}

void OdometrySensor::tick(TimeNs now) {
  wheels_.consume([&](const Sample<WheelEncoders>& s) {
    const WheelEncoders& w = s.value();
    if (!initialized_) {
      if (start_at_truth_.value()) {
        // The truth at the first encoder reading (the rover publishes both in the same instant).
        if (const auto truth = truth_.peek_latest()) {
          const Isometry3 T = robot::to_isometry(truth->value());
          pose_ = Pose2{T.translation().x(), T.translation().y(), yaw_of(T.linear())};
        }
      }
      last_left_ = w.left_m;
      last_right_ = w.right_m;
      last_stamp_ = s.stamp;
      initialized_ = true;
      return;
    }
    const double track = track_.value() > 0.0 ? track_.value() : w.track_width_m;
    const double dl = w.left_m - last_left_;
    const double dr = w.right_m - last_right_;
    pose_ = robot::integrate_wheels(pose_, dl, dr, track);
    distance_m_ += std::abs(0.5 * (dl + dr));
    const double dt = ns_to_seconds(s.stamp - last_stamp_);
    if (dt > 0.0) {
      v_ = 0.5 * (dl + dr) / dt;
      omega_ = (dr - dl) / track / dt;
    }
    last_left_ = w.left_m;
    last_right_ = w.right_m;
    last_stamp_ = s.stamp;
  });
  (void)truth_.latest();  // mark read: only the first sample matters
  if (!initialized_) return;
  odometry_.publish(now, Odometry{v_, omega_, pose_, distance_m_});
}

ImuSensor::ImuSensor(const ComponentContext& ctx) : MountedSensor(ctx, 100.0, 0.5) {}

void ImuSensor::start(TimeNs start_time) {
  MountedSensor::start(start_time);
  count_ = 0;
}

void ImuSensor::tick(TimeNs now) {
  truth_.consume([&](const Sample<Pose3DWithCovariance>& s) {
    if (count_ > 0 && s.stamp <= history_[(count_ - 1) % 3].stamp) return;
    history_[count_ % 3] = State{s.stamp, robot::to_isometry(s.value()) * T_base_sensor()};
    ++count_;
  });
  if (count_ == 0) return;
  const State& s2 = history_[(count_ - 1) % 3];
  const Mat3& R = s2.T_world_sensor.linear();
  const Vec3 gravity(0.0, 0.0, -gravity_.value());
  Vec3 omega = Vec3::Zero();
  Vec3 accel = Vec3::Zero();
  if (count_ >= 2) {
    const State& s1 = history_[(count_ - 2) % 3];
    const double dt2 = ns_to_seconds(s2.stamp - s1.stamp);
    const Eigen::AngleAxisd delta(s1.T_world_sensor.linear().transpose() * R);
    omega = delta.axis() * (delta.angle() / dt2);  // in the sensor frame
    if (count_ >= 3) {
      const State& s0 = history_[(count_ - 3) % 3];
      const double dt1 = ns_to_seconds(s1.stamp - s0.stamp);
      const Vec3 v1 = (s1.T_world_sensor.translation() - s0.T_world_sensor.translation()) / dt1;
      const Vec3 v2 = (s2.T_world_sensor.translation() - s1.T_world_sensor.translation()) / dt2;
      accel = 2.0 * (v2 - v1) / (dt1 + dt2);
    }
  }
  const Vec3 f = R.transpose() * (accel - gravity);
  imu_.publish(now, ImuSample{{omega.x(), omega.y(), omega.z()}, {f.x(), f.y(), f.z()}});
}

}  // namespace vtb::sim
