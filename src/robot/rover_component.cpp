#include "vtb/robot/rover_component.hpp"

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/world/world.hpp"

namespace vtb::robot {

namespace {
Pose3DWithCovariance pose_of(const TerrainContact& c) {
  Pose3DWithCovariance p;
  p.position = {c.position.x(), c.position.y(), c.position.z()};
  p.orientation = {c.orientation.w(), c.orientation.x(), c.orientation.y(), c.orientation.z()};
  return p;
}
}  // namespace

RoverComponent::RoverComponent(const ComponentContext& ctx) : Component(ctx) {
  periodic(100.0, 10000.0);
  truth_.set_role(OutputRole::kGroundTruth);
}

void RoverComponent::configure() {
  declare_frame(std::string(kMapFrame), kWorldFrame, Isometry3::Identity());
  const auto* world = resources() != nullptr ? resources()->find<const world::World>() : nullptr;
  if (world == nullptr) {
    throw InputError("the rover needs a world to drive on", std::nullopt, "add a 'world' section to the scenario");
  }
  const world::Heightfield& terrain = world->heightfield();
  const auto& w = waypoints_.value();
  if (w.size() % 2 != 0) throw InputError(fmt::format("'waypoints' has {} numbers; it needs x, y pairs", w.size()));
  config_ = RoverOptions{};
  for (std::size_t i = 0; i + 1 < w.size(); i += 2) config_.waypoints.emplace_back(w[i], w[i + 1]);
  config_.geometry.track_width_m = track_.value();
  config_.geometry.wheelbase_m = wheelbase_.value();
  config_.speed_mps = speed_.value();
  config_.follower.lookahead_m = lookahead_.value();
  config_.follower.max_yaw_rate_radps = max_yaw_rate_.value();
  config_.follower.goal_tolerance_m = goal_tolerance_.value();
  config_.follower.loop = loop_.value();
  config_.slip.enabled = slip_enabled_.value();
  config_.slip.soil_friction = soil_friction_.value();
  config_.slip.shear_slip = shear_slip_.value();
  config_.slip.rolling_resistance = rolling_resistance_.value();
  config_.slip.yaw_slip = yaw_slip_.value();
  config_.slip.lateral_gain = lateral_gain_.value();
  config_.slip.max_slip = max_slip_.value();
  const auto& s = start_.value();
  if (s.empty()) {
    config_.start = default_start(config_.waypoints);
  } else if (s.size() == 3) {
    config_.start = Pose2{s[0], s[1], s[2]};
  } else {
    throw InputError(fmt::format("'start' has {} numbers; it needs [x_m, y_m, yaw_rad] (or nothing)", s.size()));
  }
  config_.validate();
  // The wheels must stay on the terrain: every waypoint and the start keep the footprint inside.
  const world::Extents2 e = terrain.extents();
  const double margin = config_.geometry.half_diagonal_m();
  auto inside = [&](const Vec2& p) {
    return p.x() >= e.min_x + margin && p.x() <= e.max_x - margin && p.y() >= e.min_y + margin &&
           p.y() <= e.max_y - margin;
  };
  for (std::size_t i = 0; i < config_.waypoints.size(); ++i) {
    if (!inside(config_.waypoints[i])) {
      throw InputError(fmt::format("waypoint {} ({:.2f}, {:.2f}) leaves the terrain (x {:.1f} .. {:.1f}, y {:.1f} .. "
                                   "{:.1f}, keeping {:.2f} m for the wheels)",
                                   i, config_.waypoints[i].x(), config_.waypoints[i].y(), e.min_x, e.max_x, e.min_y,
                                   e.max_y, margin));
    }
  }
  if (!inside(config_.start.translation())) {
    throw InputError(fmt::format("the start ({:.2f}, {:.2f}) is off the terrain", config_.start.x, config_.start.y));
  }
  model_ = std::make_unique<RoverModel>(terrain, config_);
}

void RoverComponent::start(TimeNs start_time) {
  model_ = std::make_unique<RoverModel>(resources()->find<const world::World>()->heightfield(),
                                        config_);
  start_time_ = start_time;
  started_ = false;
  left_terrain_ = false;
  commanded_m_ = ground_m_ = slip_sum_ = slip_max_ = slip_min_ = 0.0;
  steps_ = 0;
  done_at_s_.reset();
}

void RoverComponent::on_param_changed(const ParamBase& param) {
  if (&param == &speed_ && model_) model_->set_speed(speed_.value());
}

void RoverComponent::tick(TimeNs now) {
  if (started_ && !left_terrain_) {
    const RoverStepInfo info = model_->step(ns_to_seconds(now - last_));
    commanded_m_ += info.commanded_m;
    ground_m_ += info.ground_m;
    slip_sum_ += info.slip;
    slip_max_ = steps_ == 0 ? info.slip : std::max(slip_max_, info.slip);
    slip_min_ = steps_ == 0 ? info.slip : std::min(slip_min_, info.slip);
    ++steps_;
    if (!model_->on_terrain()) {
      left_terrain_ = true;
      request_stop(fmt::format("the rover drove off the terrain at ({:.2f}, {:.2f})", model_->planar().x,
                               model_->planar().y));
    }
  }
  started_ = true;
  last_ = now;
  if (model_->command().done && !done_at_s_) {
    done_at_s_ = ns_to_seconds(now - start_time_);
    if (stop_at_end_.value()) request_stop("the path is done");
  }
  truth_.publish(now, pose_of(model_->contact()));
  wheels_.publish(now, WheelEncoders{model_->wheel_left_m(), model_->wheel_right_m(), config_.geometry.track_width_m});
}

nlohmann::json RoverComponent::report() const {
  nlohmann::json r{{"path_length_m", model_ ? model_->follower().length_m() : 0.0},
                   {"wheel_travel_m", commanded_m_},
                   {"ground_travel_m", ground_m_},
                   {"mean_slip", steps_ > 0 ? slip_sum_ / static_cast<double>(steps_) : 0.0},
                   {"min_slip", slip_min_},
                   {"max_slip", slip_max_},
                   {"path_done", done_at_s_.has_value()},
                   {"left_terrain", left_terrain_}};
  if (done_at_s_) r["path_done_at_s"] = *done_at_s_;
  if (model_) {
    r["final_pose"] = {{"x", model_->planar().x}, {"y", model_->planar().y}, {"yaw", model_->planar().theta},
                       {"z", model_->contact().position.z()}};
  }
  return r;
}

}  // namespace vtb::robot
