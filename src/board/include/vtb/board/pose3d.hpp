#pragma once
// vtb.Pose3DWithCovariance <-> Isometry3 (the pose; the covariance is left to the caller).

#include "vtb/board/types.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb {

/// The pose as an isometry (the quaternion normalized).
[[nodiscard]] inline Isometry3 to_isometry(const Pose3DWithCovariance& pose) {
  Isometry3 T = Isometry3::Identity();
  T.linear() = Quaternion(pose.orientation[0], pose.orientation[1], pose.orientation[2], pose.orientation[3])
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Vec3(pose.position[0], pose.position[1], pose.position[2]);
  return T;
}

/// An isometry as a pose with zero covariance.
[[nodiscard]] inline Pose3DWithCovariance to_pose3d(const Isometry3& T) {
  Pose3DWithCovariance p;
  const Vec3 t = T.translation();
  const Quaternion q(T.linear());
  p.position = {t.x(), t.y(), t.z()};
  p.orientation = {q.w(), q.x(), q.y(), q.z()};
  return p;
}

}  // namespace vtb
