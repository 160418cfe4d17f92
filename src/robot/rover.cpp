#include "vtb/robot/rover.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cassert>
#include <cmath>

#include "vtb/core/error.hpp"

namespace vtb::robot {

namespace {
void require(bool ok, const char* field, double value, const char* rule) {
  if (!ok) throw InputError(fmt::format("{} = {} must be {}", field, value, rule));
}
bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }
}  // namespace

double RoverGeometry::half_diagonal_m() const { return 0.5 * std::hypot(track_width_m, wheelbase_m); }

void RoverGeometry::validate() const {
  require(finite_positive(track_width_m), "track_width_m", track_width_m, "> 0");
  require(finite_positive(wheelbase_m), "wheelbase_m", wheelbase_m, "> 0");
}

void SlipOptions::validate() const {
  require(finite_positive(soil_friction), "slip.soil_friction", soil_friction, "> 0");
  require(finite_positive(shear_slip), "slip.shear_slip", shear_slip, "> 0");
  require(rolling_resistance >= 0.0 && std::isfinite(rolling_resistance), "slip.rolling_resistance",
          rolling_resistance, ">= 0");
  require(yaw_slip >= 0.0 && yaw_slip < 1.0, "slip.yaw_slip", yaw_slip, "in [0, 1)");
  require(lateral_gain >= 0.0 && std::isfinite(lateral_gain), "slip.lateral_gain", lateral_gain, ">= 0");
  require(max_slip > 0.0 && max_slip <= 1.0, "slip.max_slip", max_slip, "in (0, 1]");
}

double longitudinal_slip(const SlipOptions& slip, double tan_uphill) {
  if (!slip.enabled) return 0.0;
  const double mu = tan_uphill + slip.rolling_resistance;
  if (mu == 0.0) return 0.0;
  const double ratio = std::abs(mu) / slip.soil_friction;
  double s = ratio >= 1.0 ? slip.max_slip : -slip.shear_slip * std::log1p(-ratio);
  s = std::min(s, slip.max_slip);
  return mu > 0.0 ? s : -s;
}

void PathFollowerOptions::validate() const {
  require(finite_positive(lookahead_m), "lookahead_m", lookahead_m, "> 0");
  require(finite_positive(max_yaw_rate_radps), "max_yaw_rate_radps", max_yaw_rate_radps, "> 0");
  require(finite_positive(goal_tolerance_m), "goal_tolerance_m", goal_tolerance_m, "> 0");
  require(finite_positive(turn_in_place_rad), "turn_in_place_rad", turn_in_place_rad, "> 0");
}

PathFollower::PathFollower(std::vector<Vec2> waypoints, PathFollowerOptions config)
    : path_(std::move(waypoints)), config_(config) {
  assert(path_.size() >= 2);
  if (config_.loop && (path_.front() - path_.back()).norm() > 1e-9) path_.push_back(path_.front());
}

double PathFollower::length_m() const {
  double length = 0.0;
  for (std::size_t i = 1; i < path_.size(); ++i) length += (path_[i] - path_[i - 1]).norm();
  return length;
}

PathFollower::Command PathFollower::command(const Pose2& pose, double speed_mps) {
  Command cmd;
  if (done_ || path_.size() < 2) {
    cmd.done = true;
    return cmd;
  }
  const Vec2 p = pose.translation();
  const std::size_t segments = path_.size() - 1;
  // Advance the segment while the rover is past its end (projection parameter >= 1) and nearer
  // to the next segment; look a few segments ahead only.
  auto project = [&](std::size_t s, double& t) {
    const Vec2 a = path_[s];
    const Vec2 ab = path_[s + 1] - a;
    const double len2 = ab.squaredNorm();
    t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 1.0;
    return (p - (a + t * ab)).norm();
  };
  double t = 0.0;
  double best = project(segment_, t);
  for (std::size_t guard = 0; guard <= 2 * segments; ++guard) {
    if (t >= 1.0 - 1e-12) {  // past the end of the segment
      if (segment_ + 1 < segments) {
        ++segment_;
      } else if (config_.loop) {
        segment_ = 0;
        ++laps_;
      } else {
        break;
      }
      best = project(segment_, t);
      continue;
    }
    // Inside the segment: move on when the next one is nearer (the rover cuts a corner).
    if (segment_ + 1 < segments) {
      double t_next = 0.0;
      const double d_next = project(segment_ + 1, t_next);
      if (d_next < best) {
        ++segment_;
        best = d_next;
        t = t_next;
        continue;
      }
    }
    break;
  }
  const Vec2 goal = path_.back();
  if (!config_.loop && segment_ + 1 >= segments && (goal - p).norm() <= config_.goal_tolerance_m) {
    done_ = true;
    cmd.done = true;
    return cmd;
  }
  // The lookahead point: lookahead_m along the path from the projection.
  Vec2 target = goal;
  {
    double remaining = config_.lookahead_m;
    std::size_t s = segment_;
    Vec2 from = path_[s] + t * (path_[s + 1] - path_[s]);
    for (;;) {
      const double left = (path_[s + 1] - from).norm();
      if (left >= remaining) {
        target = from + (path_[s + 1] - from) * (remaining / std::max(left, 1e-12));
        break;
      }
      remaining -= left;
      from = path_[s + 1];
      if (s + 1 >= segments) {
        if (!config_.loop) {
          target = goal;
          break;
        }
        s = 0;
      } else {
        ++s;
      }
    }
  }
  const double c = std::cos(pose.theta);
  const double sn = std::sin(pose.theta);
  const Vec2 d = target - p;
  const double x_r = c * d.x() + sn * d.y();
  const double y_r = -sn * d.x() + c * d.y();
  const double dist2 = x_r * x_r + y_r * y_r;
  const double alpha = std::atan2(y_r, x_r);
  if (std::abs(alpha) > config_.turn_in_place_rad) {
    cmd.speed_mps = 0.0;
    cmd.yaw_rate_radps = std::copysign(config_.max_yaw_rate_radps, alpha);
    return cmd;
  }
  // Slow down for the last metres so the goal is met, not overshot.
  double v = speed_mps;
  if (!config_.loop && segment_ + 1 >= segments) {
    const double to_goal = (goal - p).norm();
    v = std::min(v, std::max(0.05 * speed_mps, to_goal));
  }
  const double curvature = dist2 > 1e-12 ? 2.0 * y_r / dist2 : 0.0;
  double omega = v * curvature;
  if (std::abs(omega) > config_.max_yaw_rate_radps) {
    omega = std::copysign(config_.max_yaw_rate_radps, omega);
    v = std::abs(omega / curvature);
  }
  cmd.speed_mps = v;
  cmd.yaw_rate_radps = omega;
  return cmd;
}

Isometry3 TerrainContact::transform() const {
  Isometry3 T = Isometry3::Identity();
  T.linear() = orientation.toRotationMatrix();
  T.translation() = position;
  return T;
}

TerrainContact rest_on_terrain(const world::Heightfield& terrain, const Pose2& planar, const RoverGeometry& geometry) {
  const double c = std::cos(planar.theta);
  const double s = std::sin(planar.theta);
  const Vec2 fwd(c, s);
  const Vec2 left(-s, c);
  const Vec2 centre = planar.translation();
  const double hl = 0.5 * geometry.wheelbase_m;
  const double hb = 0.5 * geometry.track_width_m;
  auto h = [&](double f, double l) {
    const Vec2 q = centre + f * fwd + l * left;
    return terrain.height_at(q.x(), q.y());
  };
  const double fl = h(hl, hb);
  const double fr = h(hl, -hb);
  const double rl = h(-hl, hb);
  const double rr = h(-hl, -hb);
  TerrainContact contact;
  contact.tan_forward = ((fl + fr) - (rl + rr)) / (2.0 * geometry.wheelbase_m);
  contact.tan_left = ((fl + rl) - (fr + rr)) / (2.0 * geometry.track_width_m);
  contact.position = Vec3(centre.x(), centre.y(), 0.25 * (fl + fr + rl + rr));
  // Plane z = z0 + tan_forward * f + tan_left * l: its gradient in the world frame.
  const Vec2 grad = contact.tan_forward * fwd + contact.tan_left * left;
  contact.normal = Vec3(-grad.x(), -grad.y(), 1.0).normalized();
  const Vec3 heading(c, s, 0.0);
  const Vec3 x_axis = (heading - heading.dot(contact.normal) * contact.normal).normalized();
  const Vec3 y_axis = contact.normal.cross(x_axis);
  Mat3 R;
  R.col(0) = x_axis;
  R.col(1) = y_axis;
  R.col(2) = contact.normal;
  contact.orientation = Quaternion(R).normalized();
  return contact;
}

Pose2 default_start(const std::vector<Vec2>& waypoints) {
  if (waypoints.empty()) return {};
  if (waypoints.size() < 2) return {waypoints[0].x(), waypoints[0].y(), 0.0};
  const Vec2 d = waypoints[1] - waypoints[0];
  return {waypoints[0].x(), waypoints[0].y(), std::atan2(d.y(), d.x())};
}

void RoverOptions::validate() const {
  geometry.validate();
  slip.validate();
  follower.validate();
  require(finite_positive(speed_mps), "speed_mps", speed_mps, "> 0");
  if (waypoints.size() < 2) {
    throw InputError(fmt::format("the path has {} waypoint(s); it needs at least 2", waypoints.size()));
  }
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (!waypoints[i].allFinite()) throw InputError(fmt::format("waypoint {} is not a finite point", i));
  }
  if (!std::isfinite(start.x) || !std::isfinite(start.y) || !std::isfinite(start.theta)) {
    throw InputError("the start pose is not finite");
  }
}

namespace {
Pose2 integrate_motion(const Pose2& pose, double ds, double dtheta, double dlateral) {
  const double mid = pose.theta + 0.5 * dtheta;
  const double c = std::cos(mid);
  const double s = std::sin(mid);
  return {pose.x + ds * c - dlateral * s, pose.y + ds * s + dlateral * c, wrap_angle(pose.theta + dtheta)};
}
}  // namespace

Pose2 integrate_wheels(const Pose2& pose, double d_left_m, double d_right_m, double track_width_m) {
  return integrate_motion(pose, 0.5 * (d_left_m + d_right_m), (d_right_m - d_left_m) / track_width_m, 0.0);
}

RoverModel::RoverModel(const world::Heightfield& terrain, RoverOptions config)
    : terrain_(&terrain), config_(std::move(config)), follower_(config_.waypoints, config_.follower),
      planar_(config_.start) {
  contact_ = rest_on_terrain(*terrain_, planar_, config_.geometry);
  update_command();
}

bool RoverModel::on_terrain() const { return terrain_->contains(planar_.x, planar_.y); }

void RoverModel::update_command() { command_ = follower_.command(planar_, config_.speed_mps); }

RoverStepInfo RoverModel::step(double dt_s) {
  RoverStepInfo info;
  const double b = config_.geometry.track_width_m;
  const double v = command_.speed_mps;
  const double omega = command_.yaw_rate_radps;
  const double d_left = (v - 0.5 * omega * b) * dt_s;
  const double d_right = (v + 0.5 * omega * b) * dt_s;
  wheel_left_m_ += d_left;
  wheel_right_m_ += d_right;

  const SlipOptions& slip = config_.slip;
  const double direction = v >= 0.0 ? 1.0 : -1.0;
  const double s = longitudinal_slip(slip, direction * contact_.tan_forward);
  const double yaw_keep = slip.enabled ? (1.0 - slip.yaw_slip) * (1.0 - std::abs(s)) : 1.0;
  const double ds = (1.0 - s) * (0.5 * (d_left + d_right));
  const double dtheta = yaw_keep * ((d_right - d_left) / b);
  const double ds_horizontal = ds / std::sqrt(1.0 + contact_.tan_forward * contact_.tan_forward);
  // Side slopes: the rover slides towards the lower side.
  const double dlateral = slip.enabled ? -slip.lateral_gain * std::abs(ds) * contact_.tan_left : 0.0;
  const Vec3 before = contact_.position;
  planar_ = integrate_motion(planar_, ds_horizontal, dtheta, dlateral);
  contact_ = rest_on_terrain(*terrain_, planar_, config_.geometry);
  info.slip = s;
  info.commanded_m = std::abs(0.5 * (d_left + d_right));
  info.ground_m = (contact_.position - before).norm();
  update_command();
  return info;
}

}  // namespace vtb::robot
