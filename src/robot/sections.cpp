// The `world` and `robot` scenario sections.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "vtb/board/registry.hpp"
#include "vtb/core/excerpt.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/robot/register.hpp"
#include "vtb/robot/rover_component.hpp"
#include "vtb/world/world.hpp"
#include "vtb/world/world_yaml.hpp"

namespace vtb::robot {

using world::YamlMap;
using world::yaml_location;

namespace {

// `--set world.mars.rocks.k=0.1`: sets the field in the section before it is read.
void apply_world_overrides(YAML::Node section, Scenario& scenario) {
  for (const ParamAssignment& o : scenario.overrides) {
    if (o.component != "world") continue;
    std::vector<std::string> keys;
    std::size_t begin = 0;
    for (;;) {
      const std::size_t dot = o.param.find('.', begin);
      keys.push_back(o.param.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin));
      if (dot == std::string::npos) break;
      begin = dot + 1;
    }
    // yaml-cpp nodes are references: reset() re-points, operator= would overwrite.
    YAML::Node node;
    node.reset(section);
    for (std::size_t k = 0; k + 1 < keys.size(); ++k) {
      if (keys[k].empty()) throw InputError("an empty key in the override", o.where);
      if (!node[keys[k]] || !node[keys[k]].IsMap()) node[keys[k]] = YAML::Node(YAML::NodeType::Map);
      YAML::Node child = node[keys[k]];
      node.reset(child);
    }
    // A copy: the section must not share a node with the override (see ScenarioValue).
    node[keys.back()] = YAML::Clone(o.value.node);
  }
  remove_overrides_if(scenario, [](const ParamAssignment& o) { return o.component == "world"; });
}

}  // namespace

void handle_world_section(const ScenarioValue& section, Scenario& scenario, Resources& resources) {
  YAML::Node node = section.node;
  if (!node.IsMap()) throw InputError("the 'world' section must be a mapping (key: value)", section.where);
  apply_world_overrides(node, scenario);
  const std::filesystem::path base_dir = std::filesystem::path(scenario.path).parent_path();
  const world::WorldSection spec = world::parse_world_section(node, scenario.path, base_dir);
  auto built = std::make_shared<const world::World>(world::build_world(spec, scenario.seed, node, scenario.path));
  resources.put(std::move(built));
}

namespace {

struct PathPoint {
  Vec2 p;
  SourceLocation where;
};

Vec2 read_point(YamlMap& m, const std::string& key) {
  if (!m.has(key)) m.fail(key, fmt::format("'{}' needs '{}' (a point [x, y])", m.path(), key));
  return world::yaml_vec2(m.node(key), m.file(), m.field(key));
}

double positive(YamlMap& m, const std::string& key, double value) {
  m.get(key, value);
  if (!(value > 0.0)) m.fail(key, fmt::format("'{}' must be > 0", m.field(key)));
  return value;
}

std::vector<PathPoint> read_path(YamlMap path, bool& loop) {
  std::vector<PathPoint> points;
  path.get("loop", loop);
  const bool has_waypoints = path.has("waypoints");
  const bool has_pattern = path.has("pattern");
  if (has_waypoints == has_pattern) {
    throw InputError("'robot.path' needs either 'waypoints' (a list of [x, y]) or a 'pattern'", path.where(),
                     "patterns: lawnmower, rectangle, circle, line");
  }
  if (has_waypoints) {
    const YAML::Node list = path.node("waypoints");
    if (!list.IsSequence()) path.fail("waypoints", "'robot.path.waypoints' must be a list of points [x, y]");
    for (std::size_t i = 0; i < list.size(); ++i) {
      points.push_back({world::yaml_vec2(list[i], path.file(), fmt::format("waypoint {}", i)),
                        yaml_location(list[i], path.file())});
    }
    path.finish();
    return points;
  }
  const YAML::Node pattern_node = path.node("pattern");
  const std::string pattern = pattern_node.IsScalar() ? pattern_node.Scalar() : "";
  const SourceLocation where = yaml_location(pattern_node, path.file());
  auto add = [&](const Vec2& p) { points.push_back({p, where}); };
  if (pattern == "lawnmower") {
    const Vec2 origin = read_point(path, "origin");
    const double length = positive(path, "length_m", 100.0);
    const double spacing = positive(path, "spacing_m", 10.0);
    int legs = 4;
    path.get("legs", legs);
    if (legs < 1) path.fail("legs", "'legs' must be >= 1");
    double heading = 0.0;
    path.get("heading_rad", heading);
    const Vec2 along(std::cos(heading), std::sin(heading));
    const Vec2 across(-along.y(), along.x());
    Vec2 p = origin;
    add(p);
    for (int leg = 0; leg < legs; ++leg) {
      p += (leg % 2 == 0 ? 1.0 : -1.0) * length * along;
      add(p);
      if (leg + 1 < legs) {
        p += spacing * across;
        add(p);
      }
    }
  } else if (pattern == "rectangle") {
    const Vec2 origin = read_point(path, "origin");
    const double sx = positive(path, "size_x_m", 20.0);
    const double sy = positive(path, "size_y_m", 20.0);
    double heading = 0.0;
    path.get("heading_rad", heading);
    const Vec2 along(std::cos(heading), std::sin(heading));
    const Vec2 across(-along.y(), along.x());
    add(origin);
    add(origin + sx * along);
    add(origin + sx * along + sy * across);
    add(origin + sy * across);
    add(origin);
  } else if (pattern == "circle") {
    const Vec2 centre = read_point(path, "centre");
    const double radius = positive(path, "radius_m", 10.0);
    int segments = 36;
    path.get("segments", segments);
    if (segments < 3) path.fail("segments", "'segments' must be >= 3");
    double start_angle = -0.5 * std::numbers::pi;
    path.get("start_angle_rad", start_angle);
    for (int k = 0; k <= segments; ++k) {
      const double a = start_angle + 2.0 * std::numbers::pi * k / segments;
      add(centre + radius * Vec2(std::cos(a), std::sin(a)));
    }
  } else if (pattern == "line") {
    add(read_point(path, "from"));
    add(read_point(path, "to"));
  } else {
    throw InputError(fmt::format("unknown path pattern {}", quote_excerpt(pattern)), where,
                     suggestion_for(pattern, {"lawnmower", "rectangle", "circle", "line"}));
  }
  path.finish();
  return points;
}

YAML::Node number_node(double v) { return YAML::Node(v); }

// rover.truth -> every unconnected input that takes the ground truth (InputBase::source_role),
// rover.wheels -> every unconnected wheel-encoder input. The inputs are read off a prototype of
// each component type (unknown types are left to the board, which reports them with their line).
void wire_rover(const ComponentSpec& rover, Scenario& scenario, const Resources& resources) {
  const auto* registry = resources.find<Registry>();
  if (registry == nullptr) throw std::logic_error("the robot section needs the registry in the resources");
  for (const auto& c : scenario.components) {
    if (registry->find_component(c.type) == nullptr) continue;
    const auto prototype = registry->create(ComponentContext{c.name, c.type, 0, nullptr});
    for (const auto& in : prototype->inputs()) {
      const bool truth = in->source_role() == OutputRole::kGroundTruth;
      const bool wheels = in->type().name == PayloadTraits<WheelEncoders>::name;
      if (!truth && !wheels) continue;
      const bool connected = std::any_of(scenario.connections.begin(), scenario.connections.end(),
                                         [&](const ConnectionSpec& k) { return k.consumer == c.name && k.input == in->name(); });
      if (!connected) scenario.connections.push_back(ConnectionSpec{rover.name, truth ? "truth" : "wheels", c.name, in->name(), c.where});
    }
  }
}

}  // namespace

void handle_robot_section(const ScenarioValue& section, Scenario& scenario, Resources& resources) {
  const std::string& file = scenario.path;
  const auto* world = resources.find<const world::World>();
  if (world == nullptr) {
    throw InputError("the 'robot' section needs a 'world' section to drive on", section.where);
  }
  YamlMap m(section.node, file, "robot");
  if (!section.node.IsMap()) throw InputError("the 'robot' section must be a mapping (key: value)", section.where);

  ComponentSpec spec;
  spec.name = "rover";
  m.get("name", spec.name);
  spec.type = "sim.rover";
  spec.where = section.where;
  spec.type_where = section.where;
  if (scenario.find_component(spec.name) != nullptr) {
    throw InputError(fmt::format("the robot section creates the component '{}', but the scenario has one already",
                                 spec.name),
                     scenario.find_component(spec.name)->where, "rename one of them (robot.name sets the rover's name)");
  }
  // Plain parameters: passed through with their own YAML values (errors then point at them).
  auto pass = [&](YamlMap& map, const std::string& key, const std::string& param) {
    if (const auto v = map.node(key)) {
      spec.params.push_back({param, map.where(key), ScenarioValue{v, yaml_location(v, file)}});
    }
  };
  pass(m, "rate_hz", "rate_hz");
  pass(m, "speed_mps", "speed_mps");
  pass(m, "track_width_m", "track_width_m");
  pass(m, "wheelbase_m", "wheelbase_m");
  pass(m, "stop_run_at_end", "stop_run_at_end");
  {
    YamlMap c = m.map("control");
    pass(c, "lookahead_m", "lookahead_m");
    pass(c, "max_yaw_rate_radps", "max_yaw_rate_radps");
    pass(c, "goal_tolerance_m", "goal_tolerance_m");
    c.finish();
  }
  if (const auto slip = m.node("slip")) {
    if (slip.IsScalar() && (slip.Scalar() == "none" || slip.Scalar() == "false")) {
      spec.params.push_back({"slip", m.where("slip"), ScenarioValue{YAML::Node(false), m.where("slip")}});
    } else {
      YamlMap s = m.map("slip");
      pass(s, "enabled", "slip");
      pass(s, "soil_friction", "soil_friction");
      pass(s, "shear_slip", "shear_slip");
      pass(s, "rolling_resistance", "rolling_resistance");
      pass(s, "yaw_slip", "yaw_slip");
      pass(s, "lateral_gain", "lateral_slip_gain");
      pass(s, "max_slip", "max_slip");
      s.finish();
    }
  }
  RoverGeometry geometry;
  m.get("track_width_m", geometry.track_width_m);
  m.get("wheelbase_m", geometry.wheelbase_m);
  bool wire = true;
  m.get("wire_sensors", wire);

  if (!m.has("path")) throw InputError("the 'robot' section needs a 'path' (waypoints or a pattern)", section.where);
  bool loop = false;
  const std::vector<PathPoint> path = read_path(m.map("path"), loop);
  if (path.size() < 2) {
    throw InputError(fmt::format("the path has {} point(s); it needs at least 2", path.size()), m.where("path"));
  }
  // The path must keep the wheels on the terrain.
  const world::Extents2 e = world->extents();
  const double margin = geometry.half_diagonal_m();
  auto inside = [&](const Vec2& p) {
    return p.x() >= e.min_x + margin && p.x() <= e.max_x - margin && p.y() >= e.min_y + margin &&
           p.y() <= e.max_y - margin;
  };
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (!inside(path[i].p)) {
      throw InputError(fmt::format("the path leaves the terrain: point {} ({:.2f}, {:.2f}) is outside x {:.1f} .. {:.1f}, "
                                   "y {:.1f} .. {:.1f} (keeping {:.2f} m for the wheels)",
                                   i, path[i].p.x(), path[i].p.y(), e.min_x + margin, e.max_x - margin,
                                   e.min_y + margin, e.max_y - margin, margin),
                       path[i].where, "move the path inside the terrain or enlarge the world");
    }
  }
  YAML::Node waypoints(YAML::NodeType::Sequence);
  std::vector<Vec2> points;
  for (const auto& p : path) {
    waypoints.push_back(number_node(p.p.x()));
    waypoints.push_back(number_node(p.p.y()));
    points.push_back(p.p);
  }
  spec.params.push_back({"waypoints", m.where("path"), ScenarioValue{waypoints, m.where("path")}});
  if (loop) spec.params.push_back({"loop", m.where("path"), ScenarioValue{YAML::Node(true), m.where("path")}});

  Pose2 start = default_start(points);
  if (const auto s = m.node("start")) {
    YamlMap sm(s, file, "robot.start");
    start.x = points.front().x();
    start.y = points.front().y();
    sm.get("x", start.x);
    sm.get("y", start.y);
    sm.get("yaw_rad", start.theta);
    sm.finish();
    if (!inside(start.translation())) {
      throw InputError(fmt::format("the start ({:.2f}, {:.2f}) is off the terrain", start.x, start.y), m.where("start"));
    }
    YAML::Node pose(YAML::NodeType::Sequence);
    pose.push_back(start.x);
    pose.push_back(start.y);
    pose.push_back(start.theta);
    spec.params.push_back({"start", m.where("start"), ScenarioValue{pose, m.where("start")}});
  }
  m.finish();

  auto info = std::make_shared<RoverStart>();
  info->name = spec.name;
  info->T_world_base = rest_on_terrain(world->heightfield(), start, geometry).transform();
  resources.put(std::shared_ptr<const RoverStart>(std::move(info)));

  if (wire) wire_rover(spec, scenario, resources);
  scenario.components.insert(scenario.components.begin(), std::move(spec));
}

}  // namespace vtb::robot

namespace vtb {

void register_robot_types(Registry& registry) {
  registry.add_payload<WheelEncoders>();
  registry.add_component<robot::RoverComponent>(
      "sim.rover", ComponentKind::kSimulation,
      "A skid-steer rover resting on the terrain (height, roll and pitch from its four wheel contacts), following a "
      "waypoint path by pure pursuit at a commanded speed. Wheel slip grows with the slope and the soil (a "
      "Janosi-Hanamoto traction curve), so the ground moves less than the wheels uphill and more downhill; side "
      "slopes make it slide sideways. Publishes the true pose and the (slip-blind) wheel encoders at the physics "
      "rate. Usually created by the scenario's `robot` section.");
  registry.add_section("world", robot::handle_world_section);
  registry.add_section("robot", robot::handle_robot_section);
}

}  // namespace vtb
