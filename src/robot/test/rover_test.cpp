// Rover motion: terrain contact, slip, path following, odometry vs truth, the robot section.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/robot/register.hpp"
#include "vtb/robot/rover.hpp"
#include "vtb/robot/rover_component.hpp"
#include "vtb/world/world.hpp"

namespace vtb::robot {
namespace {

world::Heightfield plane(double slope_x, double size = 200.0, double res = 0.5) {
  const auto n = static_cast<std::size_t>(size / res) + 1;
  world::Heightfield h(-0.5 * size, -0.5 * size, res, res, n, n);
  for (std::size_t j = 0; j < n; ++j) {
    for (std::size_t i = 0; i < n; ++i) h.node(i, j) = static_cast<float>(slope_x * h.node_x(i));
  }
  return h;
}

RoverOptions config_for(std::vector<Vec2> waypoints, bool slip) {
  RoverOptions c;
  c.waypoints = std::move(waypoints);
  c.start = default_start(c.waypoints);
  c.speed_mps = 0.5;
  c.slip.enabled = slip;
  return c;
}

// Runs the model and dead-reckons its wheel encoders the way sim.odometry does.
struct Drive {
  Pose2 truth;
  Pose2 odometry;
  double wheel_travel = 0.0;
  bool done = false;
};

Drive drive(const world::Heightfield& terrain, const RoverOptions& config, double seconds, double dt = 0.01) {
  RoverModel model(terrain, config);
  Pose2 odo = config.start;
  double left = 0.0;
  double right = 0.0;
  Drive run;
  for (int k = 0; k < static_cast<int>(seconds / dt); ++k) {
    model.step(dt);
    odo = integrate_wheels(odo, model.wheel_left_m() - left, model.wheel_right_m() - right,
                           config.geometry.track_width_m);
    run.wheel_travel += 0.5 * std::abs((model.wheel_left_m() - left) + (model.wheel_right_m() - right));
    left = model.wheel_left_m();
    right = model.wheel_right_m();
  }
  run.truth = model.planar();
  run.odometry = odo;
  run.done = model.command().done;
  return run;
}

TEST(Rover, RestsOnAPlaneWithItsSlope) {
  const auto terrain = plane(0.2);
  const TerrainContact c = rest_on_terrain(terrain, Pose2{10.0, 5.0, 0.0}, RoverGeometry{});
  EXPECT_NEAR(c.position.z(), 2.0, 1e-5);
  EXPECT_NEAR(c.tan_forward, 0.2, 1e-5);
  EXPECT_NEAR(c.tan_left, 0.0, 1e-5);
  // Nose up: the body x axis climbs.
  const Vec3 x_axis = c.orientation * Vec3::UnitX();
  EXPECT_NEAR(std::atan2(x_axis.z(), x_axis.head<2>().norm()), std::atan(0.2), 1e-5);
  // Facing north on the same slope: the left side is down (west is lower).
  const TerrainContact north = rest_on_terrain(terrain, Pose2{10.0, 5.0, 0.5 * std::numbers::pi}, RoverGeometry{});
  EXPECT_NEAR(north.tan_left, -0.2, 1e-5);
  EXPECT_NEAR(north.tan_forward, 0.0, 1e-5);
}

TEST(Rover, SlipGrowsWithSlopeAndSoil) {
  SlipOptions s;
  EXPECT_GT(longitudinal_slip(s, 0.0), 0.0);  // rolling resistance
  double previous = longitudinal_slip(s, 0.0);
  for (double grade = 0.05; grade < 0.5; grade += 0.05) {
    const double now = longitudinal_slip(s, grade);
    EXPECT_GT(now, previous) << grade;
    previous = now;
  }
  EXPECT_DOUBLE_EQ(longitudinal_slip(s, 2.0), s.max_slip);  // digs in
  EXPECT_LT(longitudinal_slip(s, -0.3), 0.0);                // skids downhill
  SlipOptions loose = s;
  loose.soil_friction = 0.4;
  EXPECT_GT(longitudinal_slip(loose, 0.2), longitudinal_slip(s, 0.2));
  SlipOptions off = s;
  off.enabled = false;
  EXPECT_EQ(longitudinal_slip(off, 0.3), 0.0);
}

TEST(Rover, FollowsAPathToItsEnd) {
  const auto terrain = plane(0.0);
  const Drive run = drive(terrain, config_for({{0, 0}, {20, 0}, {20, 15}, {0, 15}}, false), 200.0);
  EXPECT_TRUE(run.done);
  EXPECT_NEAR(run.truth.x, 0.0, 0.35);
  EXPECT_NEAR(run.truth.y, 15.0, 0.35);
}

TEST(Rover, OnFlatGroundWithoutSlipOdometryEqualsTruth) {
  const auto terrain = plane(0.0);
  RoverOptions config = config_for({{0, 0}, {30, 0}, {30, 20}, {-10, 25}, {-20, -10}}, true);
  config.slip.rolling_resistance = 0.0;  // level ground then demands no traction: zero slip
  config.slip.yaw_slip = 0.0;
  const Drive run = drive(terrain, config, 150.0);
  EXPECT_GT(run.wheel_travel, 60.0);
  EXPECT_NEAR(run.odometry.x, run.truth.x, 1e-9);
  EXPECT_NEAR(run.odometry.y, run.truth.y, 1e-9);
  EXPECT_NEAR(wrap_angle(run.odometry.theta - run.truth.theta), 0.0, 1e-9);
}

TEST(Rover, UphillSlipMakesOdometryOverestimateDownhillUnderestimate) {
  const auto terrain = plane(0.25);
  // Uphill (east, +x): the ground moves less than the wheels.
  {
    const Drive run = drive(terrain, config_for({{-40, 0}, {60, 0}}, true), 60.0);
    const double odo_progress = run.odometry.x + 40.0;
    const double true_progress = run.truth.x + 40.0;
    EXPECT_GT(odo_progress, true_progress * 1.03) << "odometry ahead of the truth uphill";
    // Without slip the horizontal progress is still shorter than the wheel travel (cos of the slope).
    const Drive no_slip = drive(terrain, config_for({{-40, 0}, {60, 0}}, false), 60.0);
    EXPECT_GT(no_slip.truth.x, run.truth.x);
    EXPECT_NEAR(no_slip.truth.x + 40.0, no_slip.wheel_travel / std::sqrt(1.0 + 0.25 * 0.25), 0.05);
  }
  // Steep downhill (west): the rover skids ahead of its wheels.
  {
    const auto steep = plane(0.5);
    const Drive run = drive(steep, config_for({{40, 0}, {-60, 0}}, true), 60.0);
    // Along the surface the base travels farther than the wheels rolled.
    const double along_slope = (40.0 - run.truth.x) * std::sqrt(1.0 + 0.5 * 0.5);
    EXPECT_GT(along_slope, run.wheel_travel * 1.05) << "skidding ahead of the wheels downhill";
    EXPECT_NEAR(40.0 - run.odometry.x, run.wheel_travel, 1e-6);
  }
}

TEST(Rover, SideSlopeSlidesTheRoverDownhill) {
  const auto terrain = plane(0.3);
  // Driving north across a slope that falls to the west: the rover drifts west (-x).
  RoverOptions config = config_for({{0, -40}, {0, 60}}, true);
  config.follower.lookahead_m = 50.0;  // a lazy controller, so the drift shows
  RoverModel model(terrain, config);
  for (int k = 0; k < 2000; ++k) model.step(0.01);
  EXPECT_LT(model.planar().x, -0.01);
}

// ---- the robot section and the sim.rover component on a board ----

Registry robot_registry() {
  Registry r;
  register_board_types(r);
  register_robot_types(r);
  return r;
}

struct Built {
  Scenario scenario;
  Resources resources;
  std::unique_ptr<Board> board;
};

std::unique_ptr<Built> build(const std::string& yaml) {
  static const Registry registry = robot_registry();
  auto b = std::make_unique<Built>();
  b->scenario = parse_scenario(yaml, "rover.yaml");
  apply_sections(registry, b->scenario, b->resources);
  b->board = std::make_unique<Board>(b->scenario, registry, &b->resources);
  return b;
}

const char* kFlatScenario = R"(seed: 3
duration: 2
world:
  generator: flat
  flat: {size_x_m: 60, size_y_m: 60, resolution_m: 0.5}
robot:
  speed_mps: 0.5
  path:
    waypoints:
      - [0, 0]
      - [20, 0]
components: []
)";

TEST(RoverComponent, SectionPrependsTheRoverWhichPublishesAtThePhysicsRate) {
  auto b = build(kFlatScenario);
  ASSERT_GE(b->scenario.components.size(), 1u);
  EXPECT_EQ(b->scenario.components.front().name, "rover");
  EXPECT_NE(b->resources.find<const RoverStart>(), nullptr);
  SchedulerOptions options;
  options.duration = 2 * kNsPerSecond;
  Scheduler(*b->board, options).run();
  const Component& rover = b->board->get("rover");
  EXPECT_EQ(rover.find_output("truth")->published(), 201u);
  auto* rc = dynamic_cast<const RoverComponent*>(&rover);
  ASSERT_NE(rc, nullptr);
  EXPECT_NEAR(rc->model().planar().x, 1.0, 0.05);  // 2 s at 0.5 m/s
}

TEST(RoverComponent, PathLeavingTheTerrainIsAnErrorAtTheWaypoint) {
  std::string yaml = kFlatScenario;
  yaml.replace(yaml.find("[20, 0]"), 7, "[45, 0]");
  try {
    build(yaml);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    ASSERT_TRUE(e.where().has_value());
    EXPECT_EQ(e.where()->line, 11);
    EXPECT_NE(e.message().find("leaves the terrain"), std::string::npos) << e.what();
  }
}

TEST(RoverComponent, UnknownKeysInTheSectionsSuggest) {
  std::string yaml = kFlatScenario;
  yaml.replace(yaml.find("speed_mps"), 9, "sped_mps");
  try {
    build(yaml);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'speed_mps'?"), std::string::npos) << e.what();
    EXPECT_EQ(e.where()->line, 7);
  }
  std::string world_yaml = kFlatScenario;
  world_yaml.replace(world_yaml.find("resolution_m"), 12, "resolutoin_m");
  try {
    build(world_yaml);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'resolution_m'?"), std::string::npos) << e.what();
    EXPECT_EQ(e.where()->line, 5);
  }
}

// `--set world.X` overrides change the world section and leave the others alone, whatever their
// order: the world's overrides were erased from the list one by one, and yaml-cpp's Node
// assignment in the vector's shift wrote each later override's value into the world section (with
// size_x_m, size_y_m and one more override, the world's size_y_m became that override's value).
TEST(RoverComponent, WorldOverridesKeepTheirValuesAndTheOthersStay) {
  static const Registry registry = robot_registry();
  Built b;
  b.scenario = parse_scenario(kFlatScenario, "rover.yaml");
  add_override(b.scenario, "world.flat.size_x_m=80");
  add_override(b.scenario, "rover.speed_mps=0.25");
  add_override(b.scenario, "world.flat.size_y_m=70");
  add_override(b.scenario, "rover.loop=true");
  add_override(b.scenario, "world.flat.resolution_m=1");
  add_override(b.scenario, "rover.track_width_m=4");
  apply_sections(registry, b.scenario, b.resources);
  const auto* built = b.resources.find<const world::World>();
  ASSERT_NE(built, nullptr);
  EXPECT_NEAR(built->extents().width(), 80.0, 1.0);
  EXPECT_NEAR(built->extents().max_y - built->extents().min_y, 70.0, 1.0);
  ASSERT_EQ(b.scenario.overrides.size(), 3u) << "the world's overrides are applied to the section";
  EXPECT_EQ(b.scenario.overrides[0].param, "speed_mps");
  EXPECT_EQ(yaml_to_json(b.scenario.overrides[0].value.node), 0.25);
  EXPECT_EQ(yaml_to_json(b.scenario.overrides[1].value.node), true);
  EXPECT_EQ(yaml_to_json(b.scenario.overrides[2].value.node), 4);
  b.board = std::make_unique<Board>(b.scenario, registry, &b.resources);
  EXPECT_EQ(b.board->get("rover").find_param("speed_mps")->value_json(), 0.25);
  EXPECT_EQ(b.board->get("rover").find_param("track_width_m")->value_json(), 4.0);
}

TEST(RoverComponent, SameSeedSamePath) {
  auto run = [] {
    auto b = build(kFlatScenario);
    SchedulerOptions options;
    options.duration = kNsPerSecond;
    Scheduler(*b->board, options).run();
    return b->board->get("rover").find_output("truth")->latest_any()->to_json();
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace vtb::robot
