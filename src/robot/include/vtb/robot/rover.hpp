#pragma once
// Rover motion on terrain, without the IO-board: a skid-steer (differential) rover resting on a
// height field, following a waypoint path with pure pursuit, with wheel slip that grows with the
// slope. The rover component (sim.rover) wraps a RoverModel; tests use the model directly.
//
// Frames: world x east, y north, z up. The rover's base frame sits at the centre of its wheel
// contact points, x forward, y left, z along the contact plane's normal.

#include <cstddef>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/world/heightfield.hpp"

namespace vtb::robot {

struct RoverGeometry {
  double track_width_m = 1.0;  // distance between the left and right wheel contacts
  double wheelbase_m = 1.0;    // distance between the front and rear wheel contacts
  /// Half the footprint's diagonal: how far the wheels reach from the base origin.
  [[nodiscard]] double half_diagonal_m() const;
  void validate() const;
};

/// Longitudinal slip from a traction-slip curve (Janosi-Hanamoto shape): the traction coefficient
/// the slope demands, mu = tan(grade) + rolling_resistance, is delivered at slip
/// s = -shear_slip * ln(1 - mu / soil_friction); beyond soil_friction the rover digs in (max_slip).
/// Downhill (mu < 0) the rover skids ahead of its wheels (negative slip).
struct SlipOptions {
  bool enabled = true;             // false: the ground moves exactly as the wheels roll
  double soil_friction = 0.6;      // mu_max: the soil's largest traction coefficient (> 0)
  double shear_slip = 0.08;        // s_k: slip at which 63 % of mu_max is mobilized (> 0)
  double rolling_resistance = 0.05;  // c_rr: traction needed on level ground (>= 0)
  double yaw_slip = 0.05;          // fraction of the commanded turn rate lost to skid steering, [0, 1)
  double lateral_gain = 0.2;       // sideways sliding on side slopes: metres per metre driven per unit side grade (>= 0)
  double max_slip = 0.9;           // |s| never exceeds this, in (0, 1]
  void validate() const;
};

/// The longitudinal slip ratio (ground motion = (1 - s) x wheel motion) for a grade `tan_uphill`
/// (tangent of the slope along the direction of travel; positive uphill).
[[nodiscard]] double longitudinal_slip(const SlipOptions& slip, double tan_uphill);

struct PathFollowerOptions {
  double lookahead_m = 2.0;         // pure-pursuit lookahead distance (> 0)
  double max_yaw_rate_radps = 0.5;  // turn-rate limit (> 0)
  double goal_tolerance_m = 0.3;    // the path is done within this distance of its last point
  double turn_in_place_rad = 1.0;   // heading errors above this are first turned away on the spot
  bool loop = false;                // the path is closed: after the last waypoint comes the first
  void validate() const;
};

/// Pure pursuit along a polyline. Progress along the path only moves forward, so a path that
/// crosses itself is followed in order.
class PathFollower {
 public:
  struct Command {
    double speed_mps = 0.0;     // forward speed
    double yaw_rate_radps = 0.0;
    bool done = false;          // the end of the path is reached
  };

  PathFollower() = default;
  /// At least two waypoints (asserted by validate at the callers).
  PathFollower(std::vector<Vec2> waypoints, PathFollowerOptions config);

  /// The command for a rover at `pose` that wants to drive at `speed_mps`.
  [[nodiscard]] Command command(const Pose2& pose, double speed_mps);
  [[nodiscard]] const std::vector<Vec2>& waypoints() const { return path_; }
  /// Length of the polyline (closed when looping).
  [[nodiscard]] double length_m() const;
  /// Index of the segment being followed.
  [[nodiscard]] std::size_t segment() const { return segment_; }
  [[nodiscard]] std::size_t laps() const { return laps_; }

 private:
  std::vector<Vec2> path_;  // closed paths repeat the first point at the end
  PathFollowerOptions config_;
  std::size_t segment_ = 0;
  std::size_t laps_ = 0;
  bool done_ = false;
};

/// The rover's pose resting on the terrain: the base at the mean height of its four wheel contacts,
/// tilted to the plane through them.
struct TerrainContact {
  Vec3 position = Vec3::Zero();         // base origin, world frame
  Quaternion orientation = Quaternion::Identity();  // world <- base
  Vec3 normal = Vec3::UnitZ();          // contact plane normal (world)
  double tan_forward = 0.0;             // slope along the heading (positive: nose up)
  double tan_left = 0.0;                // slope towards the left side (positive: left side up)
  [[nodiscard]] Isometry3 transform() const;
};

[[nodiscard]] TerrainContact rest_on_terrain(const world::Heightfield& terrain, const Pose2& planar,
                                             const RoverGeometry& geometry);

/// The default start: the first waypoint, heading towards the second.
[[nodiscard]] Pose2 default_start(const std::vector<Vec2>& waypoints);

struct RoverOptions {
  RoverGeometry geometry{};
  SlipOptions slip{};
  PathFollowerOptions follower{};
  double speed_mps = 0.3;         // commanded forward speed (> 0)
  std::vector<Vec2> waypoints;    // at least two
  Pose2 start{};                  // planar start pose (see default_start)
  void validate() const;
};

/// One physics step's worth of bookkeeping.
struct RoverStepInfo {
  double slip = 0.0;            // longitudinal slip ratio used
  double commanded_m = 0.0;     // mean wheel travel of the step
  double ground_m = 0.0;        // true travel of the base (3D) in the step
};

class RoverModel {
 public:
  RoverModel(const world::Heightfield& terrain, RoverOptions config);

  /// Advances by dt seconds with the command held since the last step, then computes the next
  /// command from the new pose. Returns what happened in the step.
  RoverStepInfo step(double dt_s);
  /// Changes the commanded speed (takes effect at the next command).
  void set_speed(double speed_mps) { config_.speed_mps = speed_mps; }

  [[nodiscard]] const Pose2& planar() const { return planar_; }
  [[nodiscard]] const TerrainContact& contact() const { return contact_; }
  [[nodiscard]] double wheel_left_m() const { return wheel_left_m_; }
  [[nodiscard]] double wheel_right_m() const { return wheel_right_m_; }
  [[nodiscard]] const PathFollower::Command& command() const { return command_; }
  [[nodiscard]] const PathFollower& follower() const { return follower_; }
  [[nodiscard]] const RoverOptions& config() const { return config_; }
  /// The base origin is on the terrain (false once the rover drove off its edge).
  [[nodiscard]] bool on_terrain() const;

 private:
  void update_command();

  const world::Heightfield* terrain_;
  RoverOptions config_;
  PathFollower follower_;
  Pose2 planar_;
  TerrainContact contact_;
  PathFollower::Command command_;
  double wheel_left_m_ = 0.0;
  double wheel_right_m_ = 0.0;
};

/// Dead reckoning from wheel travel increments, the same arithmetic the rover's truth uses (so
/// that without slip, on level ground, both agree).
[[nodiscard]] Pose2 integrate_wheels(const Pose2& pose, double d_left_m, double d_right_m, double track_width_m);

}  // namespace vtb::robot
