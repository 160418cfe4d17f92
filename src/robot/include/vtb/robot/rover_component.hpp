#pragma once
// sim.rover: the rover on the IO-board. Periodic at the physics rate; publishes its true pose
// (`truth`, world frame) and its wheel encoders (`wheels`, the commanded wheel motion that wheel
// odometry integrates). Needs the world resource (std::shared_ptr<const world::World>).
// Frames: the simulation's map is its world; the rover declares map as a child of world at the
// identity (vtb/board/frames.hpp). Its truth places base_link_truth in world (the recording's
// transform tree takes it by the output's role, ground truth).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/board/pose3d.hpp"
#include "vtb/board/types.hpp"
#include "vtb/robot/rover.hpp"
#include "vtb/robot/types.hpp"

namespace vtb::robot {

/// Shared, read-only facts about the rover of a scenario, put into Resources by the `robot` section
/// so that sensors can check their mounts at configure time (a sensor inside the ground).
struct RoverStart {
  std::string name;             // the rover component's name
  Isometry3 T_world_base = Isometry3::Identity();  // pose at the start, resting on the terrain
};

/// Pose3DWithCovariance <-> Isometry3: the board's (vtb/board/pose3d.hpp), under their old names here.
using vtb::to_isometry;
using vtb::to_pose3d;

class RoverComponent final : public Component {
 public:
  explicit RoverComponent(const ComponentContext& ctx);
  void configure() override;
  void start(TimeNs start_time) override;
  void tick(TimeNs now) override;
  void on_param_changed(const ParamBase& param) override;
  [[nodiscard]] nlohmann::json report() const override;

  /// The model (after configure).
  [[nodiscard]] const RoverModel& model() const { return *model_; }
  /// The configuration built from the parameters (after configure).
  [[nodiscard]] const RoverOptions& config() const { return config_; }

 private:
  Output<Pose3DWithCovariance>& truth_ = output<Pose3DWithCovariance>(
      "truth", "true pose of the base frame in the world frame, at the physics rate", std::string(kWorldFrame));
  Output<WheelEncoders>& wheels_ =
      output<WheelEncoders>("wheels", "cumulative commanded wheel travel (blind to slip), at the physics rate");

  Param<double>& speed_ = param<double>("speed_mps", 0.3).unit("m/s").range(1e-3, 20.0).runtime()
                              .doc("commanded forward speed");
  Param<std::vector<double>>& waypoints_ = param<std::vector<double>>("waypoints")
                                               .unit("m")
                                               .doc("path as x0, y0, x1, y1, ... in the world frame (>= 2 points)");
  Param<bool>& loop_ = param<bool>("loop", false).doc("closed path: after the last waypoint comes the first, for ever");
  Param<std::vector<double>>& start_ = param<std::vector<double>>("start", {})
                                           .doc("start pose [x_m, y_m, yaw_rad]; empty: the first waypoint, facing the second");
  Param<double>& track_ = param<double>("track_width_m", 1.0).unit("m").range(0.05, 20.0)
                              .doc("distance between the left and right wheel contacts");
  Param<double>& wheelbase_ = param<double>("wheelbase_m", 1.0).unit("m").range(0.05, 30.0)
                                  .doc("distance between the front and rear wheel contacts");
  Param<double>& lookahead_ = param<double>("lookahead_m", 2.0).unit("m").range(0.05, 100.0)
                                  .doc("pure-pursuit lookahead distance");
  Param<double>& max_yaw_rate_ = param<double>("max_yaw_rate_radps", 0.5).unit("rad/s").range(1e-3, 10.0)
                                     .doc("turn-rate limit");
  Param<double>& goal_tolerance_ = param<double>("goal_tolerance_m", 0.3).unit("m").range(1e-3, 100.0)
                                       .doc("the path is done within this distance of its last point");
  Param<bool>& stop_at_end_ = param<bool>("stop_run_at_end", false)
                                  .doc("end the run when the path is done (otherwise the rover waits there)");
  Param<bool>& slip_enabled_ = param<bool>("slip", true).doc("model wheel slip (false: the ground moves as the wheels roll)");
  Param<double>& soil_friction_ = param<double>("soil_friction", 0.6).range(0.01, 2.0)
                                      .doc("largest traction coefficient the soil delivers (mu_max)");
  Param<double>& shear_slip_ = param<double>("shear_slip", 0.08).range(1e-4, 1.0)
                                   .doc("slip at which 63 % of the soil's traction is mobilized (Janosi-Hanamoto)");
  Param<double>& rolling_resistance_ = param<double>("rolling_resistance", 0.05).range(0.0, 1.0)
                                           .doc("traction coefficient needed on level ground");
  Param<double>& yaw_slip_ = param<double>("yaw_slip", 0.05).range(0.0, 0.99)
                                 .doc("fraction of the commanded turn rate lost to skid steering");
  Param<double>& lateral_gain_ = param<double>("lateral_slip_gain", 0.2).range(0.0, 10.0)
                                     .doc("sideways sliding on side slopes, metres per metre driven per unit side grade");
  Param<double>& max_slip_ = param<double>("max_slip", 0.9).range(0.01, 1.0).doc("largest slip ratio (digging in)");

  RoverOptions config_;
  std::unique_ptr<RoverModel> model_;
  TimeNs last_ = 0;
  bool started_ = false;
  bool left_terrain_ = false;
  // Statistics for the report.
  double commanded_m_ = 0.0;
  double ground_m_ = 0.0;
  double slip_sum_ = 0.0;
  double slip_max_ = 0.0;
  double slip_min_ = 0.0;
  std::uint64_t steps_ = 0;
  std::optional<double> done_at_s_;
  TimeNs start_time_ = 0;
};

}  // namespace vtb::robot
