// The ideal simulated sensors, tested through their components on small boards.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/robot/register.hpp"
#include "vtb/robot/rover_component.hpp"
#include "vtb/sensors/sim/laser.hpp"
#include "vtb/sensors/sim/motion.hpp"
#include "vtb/sensors/types.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {
namespace {

/// Publishes a fixed base pose (x, y, z, yaw), turning at yaw_rate_radps.
class PoseSource final : public Component {
 public:
  explicit PoseSource(const ComponentContext& ctx) : Component(ctx) { periodic(100.0); }
  void tick(TimeNs now) override {
    const auto& p = pose_.value();
    const double yaw = p[3] + yaw_rate_.value() * ns_to_seconds(now);
    Isometry3 T = Isometry3::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    T.translation() = Vec3(p[0], p[1], p[2]);
    out_.publish(now, robot::to_pose3d(T));
  }

 private:
  Output<Pose3DWithCovariance>& out_ = output<Pose3DWithCovariance>("truth", "pose", "world");
  Param<std::vector<double>>& pose_ = param<std::vector<double>>("pose", std::vector<double>{0, 0, 0, 0});
  Param<double>& yaw_rate_ = param<double>("yaw_rate_radps", 0.0);
};

/// Takes the true pose on an input with an unusual name, declared by its role.
class TruthTaker final : public Component {
 public:
  explicit TruthTaker(const ComponentContext& ctx) : Component(ctx) { pose_.set_source_role(OutputRole::kGroundTruth); }
  void react(TimeNs) override {}

 private:
  Input<Pose3DWithCovariance>& pose_ = input<Pose3DWithCovariance>("true_pose", InputKind::kPassive, "the true pose");
};

/// An input named "truth" that does not declare the ground-truth role (an estimate, say).
class PlainTaker final : public Component {
 public:
  explicit PlainTaker(const ComponentContext& ctx) : Component(ctx) {}
  void react(TimeNs) override {}

 private:
  Input<Pose3DWithCovariance>& pose_ = input<Pose3DWithCovariance>("truth", InputKind::kPassive, "a pose");
};

Registry sim_registry() {
  Registry r;
  register_board_types(r);
  register_robot_types(r);
  register_sensor_types(r);
  r.add_component<PoseSource>("test.pose", ComponentKind::kUtility, "a fixed pose");
  r.add_component<TruthTaker>("test.truth_taker", ComponentKind::kExperiment, "takes the true pose");
  r.add_component<PlainTaker>("test.plain_taker", ComponentKind::kExperiment, "takes a pose named truth");
  return r;
}

const Registry& registry() {
  static const Registry r = sim_registry();
  return r;
}

// Flat ground at z = 0, a trunk (radius 0.5) at (10, 0), a wall (rock) in the plane x = 15.
std::shared_ptr<const world::World> test_world() {
  world::WorldContent content;
  content.heightfield = world::Heightfield(-30.0, -30.0, 0.5, 0.5, 121, 121, 0.0F);
  content.materials.add(world::Material{"ground", 0.2, 0.3});
  const world::MaterialId bark = content.materials.add(world::Material{"bark", 0.2, 0.45});
  const world::MaterialId stone = content.materials.add(world::Material{"stone", 0.2, 0.6});
  world::CylinderObject trunk;
  trunk.id = 5;
  trunk.cls = world::ObjectClass::tree;
  trunk.material = bark;
  trunk.axis_xy = Vec2(10.0, 0.0);
  trunk.z_base = -1.0;
  trunk.z_top = 10.0;
  trunk.radius_base = trunk.radius_top = 0.5;
  content.objects.add_cylinder(trunk);
  world::MeshObject wall;
  wall.id = 7;
  wall.cls = world::ObjectClass::rock;
  wall.material = stone;
  wall.first_triangle = 0;
  wall.triangle_count = 2;
  content.objects.meshes.push_back(wall);
  content.objects.mesh.vertices = {{15.0F, -8.0F, -1.0F}, {15.0F, 8.0F, -1.0F}, {15.0F, 8.0F, 6.0F}, {15.0F, -8.0F, 6.0F}};
  content.objects.mesh.triangles = {{0, 2, 1}, {0, 3, 2}};
  content.catalogue.add({5, world::ObjectClass::tree, Vec3(10, 0, 0), 1.0, 10.0, 0.0});
  content.catalogue.add({7, world::ObjectClass::rock, Vec3(15, 0, 0), 16.0, 6.0, 0.0});
  return std::make_shared<const world::World>(std::move(content));
}

struct Rig {
  Resources resources;
  std::unique_ptr<Board> board;
};

std::unique_ptr<Rig> rig(const std::string& components_yaml, bool with_rover_start = false) {
  auto r = std::make_unique<Rig>();
  r->resources.put(test_world());
  if (with_rover_start) {
    auto start = std::make_shared<robot::RoverStart>();
    start->name = "pose";
    r->resources.put(std::shared_ptr<const robot::RoverStart>(start));
  }
  const std::string yaml = "seed: 1\nduration: 1\ncomponents:\n  - name: pose\n    type: test.pose\n" + components_yaml;
  const Scenario s = parse_scenario(yaml, "sim.yaml");
  r->board = std::make_unique<Board>(s, registry(), &r->resources);
  return r;
}

template <class T>
T latest(const Board& board, const std::string& component, const std::string& port) {
  const auto any = board.get(component).find_output(port)->latest_any();
  EXPECT_TRUE(any.has_value());
  return *std::static_pointer_cast<const T>(any->payload);
}

void run(Board& board, double seconds = 0.0) {
  SchedulerOptions options;
  options.duration = seconds_to_ns(seconds);
  Scheduler(board, options).run();
}

TEST(Laser, PlanarScanMeetsTheAnalyticTrunkAndWall) {
  auto r = rig(R"(  - name: laser
    type: sim.laser_2d
    params: {fov_rad: 0.2, beams: 21, z_m: 1.0, max_range_m: 40}
connections:
  - pose.truth -> laser.truth
)");
  run(*r->board);
  const auto scan = latest<LaserScan>(*r->board, "laser", "scan");
  ASSERT_EQ(scan.size(), 21u);
  ASSERT_TRUE(scan.consistent());
  int trunk_hits = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const double az = scan.azimuth_rad[i];
    EXPECT_NEAR(az, -0.1 + 0.01 * static_cast<double>(i), 1e-6);
    const double disc = 0.25 - 100.0 * std::sin(az) * std::sin(az);
    if (disc >= 0.0) {
      ++trunk_hits;
      EXPECT_NEAR(scan.range_m[i], 10.0 * std::cos(az) - std::sqrt(disc), 1e-3) << i;
      EXPECT_EQ(scan.hit_class[i], HitClass::kTree);
      EXPECT_EQ(scan.object_id[i], 5u);
      EXPECT_NEAR(scan.reflectivity[i], 0.45, 1e-6);
    } else {
      EXPECT_NEAR(scan.range_m[i], 15.0 / std::cos(az), 1e-3) << i;
      EXPECT_EQ(scan.hit_class[i], HitClass::kRock);
      EXPECT_EQ(scan.object_id[i], 7u);
      EXPECT_NEAR(scan.incidence_rad[i], std::abs(az), 1e-5);
      EXPECT_NEAR(scan.reflectivity[i], 0.6, 1e-6);
    }
  }
  EXPECT_EQ(trunk_hits, 11);  // |az| <= 0.05 < asin(0.05)
  const Vec3 p = scan.point(10);
  EXPECT_NEAR(p.x(), 9.5, 1e-3);
}

TEST(Laser, GroundRangesAndNothingBeyondMaxRange) {
  // Beams backwards (away from the trunk and wall) and down; one forward beam at the wall 15 m away.
  auto r = rig(R"(  - name: lidar
    type: sim.laser_3d
    params: {pattern: directions, z_m: 1.5, max_range_m: 12,
             directions_rad: [3.14159, -0.3, 2.5, -0.6, 3.0, -1.2, 0.3, 0.0, 3.14159, 0.2]}
connections:
  - pose.truth -> lidar.truth
)");
  run(*r->board);
  const auto scan = latest<LaserScan>(*r->board, "lidar", "scan");
  ASSERT_EQ(scan.size(), 5u);
  const double el[] = {-0.3, -0.6, -1.2};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(scan.range_m[i], 1.5 / std::sin(-el[i]), 1e-3) << i;
    EXPECT_EQ(scan.hit_class[i], HitClass::kGround);
    EXPECT_EQ(scan.object_id[i], 0u);
    EXPECT_NEAR(scan.incidence_rad[i], 0.5 * std::numbers::pi + el[i], 1e-5) << i;
  }
  // The wall at 15 / cos(0.3) = 15.7 m is beyond 12 m; the upward beam hits nothing.
  for (int i = 3; i < 5; ++i) {
    EXPECT_FALSE(scan.has_return(i)) << i;
    EXPECT_EQ(scan.hit_class[i], HitClass::kNone);
    EXPECT_EQ(scan.reflectivity[i], 0.0F);
  }
}

TEST(Laser, MinRangeSuppressesNearHits) {
  auto r = rig(R"(  - name: lidar
    type: sim.laser_3d
    params: {pattern: directions, z_m: 1.0, min_range_m: 2.0, directions_rad: [3.14159, -1.5, 3.14159, -0.4]}
connections:
  - pose.truth -> lidar.truth
)");
  run(*r->board);
  const auto scan = latest<LaserScan>(*r->board, "lidar", "scan");
  EXPECT_FALSE(scan.has_return(0));                      // ground at 1.003 m
  EXPECT_NEAR(scan.range_m[1], 1.0 / std::sin(0.4), 1e-3);  // 2.57 m
}

TEST(Laser, SpinningPatternShape) {
  const BeamPattern p = spinning_pattern(even_elevations(16, -0.26, 0.26), 2.0 * std::numbers::pi, 100);
  EXPECT_EQ(p.size(), 1600u);
  EXPECT_NEAR(p.elevation_rad[15], 0.26, 1e-6);
  EXPECT_NEAR(p.azimuth_rad[16] - p.azimuth_rad[0], 2.0 * std::numbers::pi / 100, 1e-6);
  for (const auto& d : p.direction) EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  for (double x = 0.0; x <= 1.0; x += 0.01) EXPECT_NEAR(acos_unit(x), std::acos(x), 3e-8);
}

TEST(Laser, BadInputIsAnInputError) {
  EXPECT_THROW(rig("  - name: l\n    type: sim.laser_2d\n    params: {beams: 0}\n"), InputError);
  EXPECT_THROW(rig("  - name: l\n    type: sim.laser_2d\n    params: {rate_hz: 0}\n"), InputError);
  EXPECT_THROW(rig("  - name: l\n    type: sim.laser_2d\n    params: {min_range_m: 5, max_range_m: 4}\n"), InputError);
  EXPECT_THROW(rig("  - name: l\n    type: sim.laser_3d\n    params: {columns: -3}\n"), InputError);
  EXPECT_THROW(rig("  - name: l\n    type: sim.laser_3d\n    params: {pattern: directions, directions_rad: [1]}\n"),
               InputError);
  try {
    rig("  - name: l\n    type: sim.laser_2d\n    params: {z_m: -0.2}\n", true);
    FAIL() << "a sensor inside the ground";
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("inside the ground"), std::string::npos) << e.what();
    EXPECT_EQ(e.where()->line, 6);
  }
  // Unconnected pose: an error when the run starts.
  auto r = rig("  - name: l\n    type: sim.laser_2d\n");
  EXPECT_THROW(run(*r->board), InputError);
}

TEST(Imu, StaticAndTurning) {
  auto r = rig(R"(  - name: imu
    type: sim.imu
    params: {gravity_mps2: 3.71}
connections:
  - pose.truth -> imu.truth
)");
  run(*r->board, 0.1);
  auto s = latest<ImuSample>(*r->board, "imu", "imu");
  EXPECT_NEAR(s.specific_force_mps2[2], 3.71, 1e-9);
  EXPECT_NEAR(s.angular_velocity_radps[2], 0.0, 1e-12);
  auto turning = rig(R"(    params: {yaw_rate_radps: 0.3}
  - name: imu
    type: sim.imu
    params: {x_m: 1.0}
connections:
  - pose.truth -> imu.truth
)");
  run(*turning->board, 0.5);
  s = latest<ImuSample>(*turning->board, "imu", "imu");
  EXPECT_NEAR(s.angular_velocity_radps[2], 0.3, 1e-6);
  // An IMU 1 m ahead of the turning axis feels the centripetal acceleration w^2 r towards it.
  EXPECT_NEAR(s.specific_force_mps2[0], -0.09, 1e-3);
  EXPECT_NEAR(s.specific_force_mps2[2], 3.72076, 1e-6);
}

TEST(PoseSensors, CompassInclinometerGpsSun) {
  auto r = rig(R"(    params: {pose: [3, 4, 0, 0.5]}
  - name: compass
    type: sim.compass
  - name: gps
    type: sim.gps
    params: {x_m: 1.0, z_m: 2.0}
  - name: incl
    type: sim.inclinometer
  - name: sun
    type: sim.sun_sensor
    params: {sun_azimuth_rad: 1.5707963267948966, sun_elevation_rad: 0.7853981633974483}
connections:
  - pose.truth -> compass.truth
  - pose.truth -> gps.truth
  - pose.truth -> incl.truth
  - pose.truth -> sun.truth
)");
  run(*r->board);
  EXPECT_NEAR(latest<CompassHeading>(*r->board, "compass", "heading").heading_rad, 0.5, 1e-12);
  const auto fix = latest<GpsFix>(*r->board, "gps", "fix");
  EXPECT_EQ(fix.status, GpsFix::Status::kFix);
  EXPECT_NEAR(fix.position[0], 3.0 + std::cos(0.5), 1e-12);
  EXPECT_NEAR(fix.position[1], 4.0 + std::sin(0.5), 1e-12);
  EXPECT_NEAR(fix.position[2], 2.0, 1e-12);
  const auto incl = latest<Inclination>(*r->board, "incl", "inclination");
  EXPECT_NEAR(incl.roll_rad, 0.0, 1e-12);
  EXPECT_NEAR(incl.pitch_rad, 0.0, 1e-12);
  // Sun in the east at 45 degrees; the rover faces 0.5 rad north of east.
  const auto sun = latest<SunDirection>(*r->board, "sun", "sun");
  ASSERT_TRUE(sun.visible);
  const double c = std::cos(0.25 * std::numbers::pi);
  EXPECT_NEAR(sun.direction[0], c * std::cos(-0.5), 1e-9);
  EXPECT_NEAR(sun.direction[1], c * std::sin(-0.5), 1e-9);
  EXPECT_NEAR(sun.direction[2], c, 1e-9);
}

TEST(PoseSensors, TheWorldsSunIsTheSunSensorsWithoutItsOwn) {
  // world.sun in the east at 45 degrees; the test pose faces 0.5 rad north of east. A second sun
  // sensor with its own elevation sees its own sun.
  const std::string yaml =
      "seed: 2\nduration: 1\nworld:\n  generator: flat\n  flat: {size_x_m: 60, size_y_m: 60, resolution_m: 0.5}\n"
      "  sun: {azimuth_rad: 1.5707963267948966, elevation_rad: 0.7853981633974483}\n"
      "components:\n  - name: pose\n    type: test.pose\n    params: {pose: [3, 4, 0, 0.5]}\n"
      "  - name: sun\n    type: sim.sun_sensor\n"
      "  - name: own\n    type: sim.sun_sensor\n    params: {sun_elevation_rad: 1.2, check_occlusion: false}\n"
      "connections:\n  - pose.truth -> sun.truth\n  - pose.truth -> own.truth\n";
  Scenario sc = parse_scenario(yaml, "sun.yaml");
  Resources resources;
  apply_sections(registry(), sc, resources);
  Board board(sc, registry(), &resources);
  run(board);
  const auto sun = latest<SunDirection>(board, "sun", "sun");
  ASSERT_TRUE(sun.visible);
  const double c = std::cos(0.25 * std::numbers::pi);
  EXPECT_NEAR(sun.direction[0], c * std::cos(-0.5), 1e-9);
  EXPECT_NEAR(sun.direction[1], c * std::sin(-0.5), 1e-9);
  EXPECT_NEAR(sun.direction[2], c, 1e-9);
  EXPECT_NEAR(latest<SunDirection>(board, "own", "sun").direction[2], std::sin(1.2), 1e-9);
  // An elevation past the zenith (2 rad) is an error naming world.sun.
  Scenario bad = parse_scenario(
      "seed: 2\nduration: 1\nworld:\n  generator: flat\n  sun: {azimuth_rad: 0, elevation_rad: 2}\n"
      "components:\n  - name: sun\n    type: sim.sun_sensor\n",
      "bad.yaml");
  Resources none;
  try {
    apply_sections(registry(), bad, none);
    ADD_FAILURE() << "an elevation of 2 rad was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("world.sun"), std::string::npos) << e.what();
  }
}

TEST(PoseSensors, SunBehindTheWallIsHidden) {
  auto r = rig(R"(    params: {pose: [12, 0, 0, 0]}
  - name: sun
    type: sim.sun_sensor
    params: {sun_azimuth_rad: 1.5707963267948966, sun_elevation_rad: 0.3}
connections:
  - pose.truth -> sun.truth
)");
  run(*r->board);
  EXPECT_FALSE(latest<SunDirection>(*r->board, "sun", "sun").visible);
}

// ---- with a rover: odometry against truth ----

std::unique_ptr<Rig> rover_rig(const std::string& slip, const std::string& world) {
  auto r = std::make_unique<Rig>();
  const std::string yaml = "seed: 2\nduration: 40\nworld:\n" + world +
                           "robot:\n  speed_mps: 0.5\n  slip: " + slip +
                           "\n  path: {waypoints: [[0, 0], [10, 0], [10, 8], [-5, 8]]}\n"
                           "components:\n  - name: odo\n    type: sim.odometry\n";
  Scenario s = parse_scenario(yaml, "rover.yaml");
  apply_sections(registry(), s, r->resources);
  r->board = std::make_unique<Board>(s, registry(), &r->resources);
  return r;
}

// The robot section wires rover.truth to every unconnected input that declares the ground-truth
// role (whatever its name or its component's type), rover.wheels to wheel-encoder inputs, and
// leaves alone inputs without the role and inputs the scenario connects itself.
TEST(RobotSection, WiresTheRoverByTheInputsRole) {
  const std::string yaml =
      "seed: 2\nduration: 1\nworld:\n  generator: flat\n  flat: {size_x_m: 60, size_y_m: 60, resolution_m: 0.5}\n"
      "robot:\n  speed_mps: 0.5\n  path: {waypoints: [[0, 0], [10, 0]]}\n"
      "components:\n  - name: odo\n    type: sim.odometry\n  - name: taker\n    type: test.truth_taker\n"
      "  - name: plain\n    type: test.plain_taker\n  - name: pose\n    type: test.pose\n"
      "  - name: taker2\n    type: test.truth_taker\n"
      "connections:\n  - pose.truth -> taker2.true_pose\n";
  Scenario s = parse_scenario(yaml, "wire.yaml");
  Resources resources;
  apply_sections(registry(), s, resources);
  std::vector<std::string> wired;
  for (const auto& c : s.connections) wired.push_back(c.to_string());
  std::sort(wired.begin(), wired.end());
  EXPECT_EQ(wired, (std::vector<std::string>{"pose.truth -> taker2.true_pose", "rover.truth -> odo.truth",
                                             "rover.truth -> taker.true_pose", "rover.wheels -> odo.wheels"}));
  EXPECT_NO_THROW(Board(s, registry(), &resources));
}

TEST(Odometry, EqualsTruthOnFlatGroundWithoutSlipAndDriftsOnSlopes) {
  const std::string flat = "  generator: flat\n  flat: {size_x_m: 60, size_y_m: 60, resolution_m: 0.5}\n";
  auto r = rover_rig("{rolling_resistance: 0, yaw_slip: 0}", flat);
  run(*r->board, 40.0);
  const auto odo = latest<Odometry>(*r->board, "odo", "odometry");
  const auto& rover = dynamic_cast<const robot::RoverComponent&>(r->board->get("rover"));
  EXPECT_GT(odo.distance_m, 15.0);
  EXPECT_NEAR(odo.pose.x, rover.model().planar().x, 1e-9);
  EXPECT_NEAR(odo.pose.y, rover.model().planar().y, 1e-9);
  EXPECT_NEAR(wrap_angle(odo.pose.theta - rover.model().planar().theta), 0.0, 1e-9);
  EXPECT_EQ(r->board->get("odo").inputs()[0]->dropped(), 0u);

  // Mars-like relief with default slip: odometry and truth part.
  const std::string mars = "  generator: mars\n  mars: {size_x_m: 60, size_y_m: 60, resolution_m: 0.5, "
                           "relief: {amplitude_m: 3}, rocks: {k: 0}}\n";
  auto m = rover_rig("{soil_friction: 0.5}", mars);
  run(*m->board, 40.0);
  const auto o = latest<Odometry>(*m->board, "odo", "odometry");
  const auto& rv = dynamic_cast<const robot::RoverComponent&>(m->board->get("rover"));
  EXPECT_GT(std::hypot(o.pose.x - rv.model().planar().x, o.pose.y - rv.model().planar().y), 0.02);
}

}  // namespace
}  // namespace vtb::sim
