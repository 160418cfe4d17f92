#pragma once
// Poses and frames. Names carry their frames: T_world_robot maps points from the robot frame into
// the world frame (p_world = T_world_robot * p_robot). Angles are radians, lengths metres.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace vtb {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Isometry3 = Eigen::Isometry3d;
using Quaternion = Eigen::Quaterniond;

/// Wraps an angle to (-pi, pi].
[[nodiscard]] inline double wrap_angle(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  if (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

/// The cross-product matrix of v: skew(v) * w = v x w.
[[nodiscard]] inline Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// The adjoint of a pose for perturbations ordered (translation, rotation): Exp(Ad xi) T = T Exp(xi),
/// so a covariance C of a perturbation on the right of T is Ad C Ad^T on its left.
[[nodiscard]] inline Mat6 adjoint(const Isometry3& T) {
  Mat6 a = Mat6::Zero();
  const Mat3 R = T.linear();
  a.topLeftCorner<3, 3>() = R;
  a.topRightCorner<3, 3>() = skew(T.translation()) * R;
  a.bottomRightCorner<3, 3>() = R;
  return a;
}

/// A planar pose (SE(2)): position and heading (yaw, counter-clockwise from +x).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;

  [[nodiscard]] Vec2 translation() const { return {x, y}; }

  /// this * other: apply `other` in this pose's frame.
  [[nodiscard]] Pose2 operator*(const Pose2& other) const {
    const double c = std::cos(theta);
    const double s = std::sin(theta);
    return {x + c * other.x - s * other.y, y + s * other.x + c * other.y, wrap_angle(theta + other.theta)};
  }

  [[nodiscard]] Vec2 operator*(const Vec2& p) const {
    const double c = std::cos(theta);
    const double s = std::sin(theta);
    return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
  }

  [[nodiscard]] Pose2 inverse() const {
    const double c = std::cos(theta);
    const double s = std::sin(theta);
    return {-c * x - s * y, s * x - c * y, wrap_angle(-theta)};
  }

  friend bool operator==(const Pose2&, const Pose2&) = default;
};

/// The motion of a body that drives at a constant forward speed v [m/s] and turn rate omega
/// [rad/s] for dt [s], as a pose increment in its own frame at the start (compose it:
/// pose * arc_increment(...)). Exact for any turn rate: the chord of the arc,
///   chord = v dt sin(omega dt / 2) / (omega dt / 2),   along the heading turned by omega dt / 2,
/// and a straight line when |omega dt / 2| <= 1e-12 (where sin(h) / h is 1 in double precision).
/// Every odometry integrator of vtb (wheel-odometry error model, importers' dead reckoning, the
/// Visual GPS motion input, the particle filter) uses this one.
[[nodiscard]] inline Pose2 arc_increment(double v_mps, double omega_radps, double dt_s) {
  const double dtheta = omega_radps * dt_s;
  const double half = 0.5 * dtheta;
  const double chord = std::abs(half) > 1e-12 ? v_mps * dt_s * std::sin(half) / half : v_mps * dt_s;
  return Pose2{chord * std::cos(half), chord * std::sin(half), dtheta};
}

}  // namespace vtb
