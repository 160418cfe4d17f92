#pragma once
// The robot module's registrations: the sim.rover component, the WheelEncoders payload, and the
// handlers of the scenario's `world` and `robot` sections.
//
// `world` builds the world (vtb::world::World, from the section and derive_seed(seed, "world")) and
// puts it into Resources as std::shared_ptr<const world::World>. `--set world.<field>=value`
// overrides change the section before it is read (e.g. --set world.mars.rocks.k=0.1).
//
// `robot` checks the rover against the world (a path leaving the terrain is an error at the
// waypoint), puts a RoverStart resource, and prepends the rover component (default name "rover",
// type sim.rover) to the scenario's components, so it runs first in every instant. Unless
// `wire_sensors: false`, every input that takes the ground truth (InputBase::source_role: the
// simulated sensors', experiment.detection_score's) and is not connected in the scenario gets
// `rover.truth -> COMPONENT.INPUT`, and every unconnected wheel-encoder input `rover.wheels`.

#include "vtb/board/registry.hpp"

namespace vtb {

void register_robot_types(Registry& registry);

namespace robot {
/// The section handlers alone (register_robot_types adds them).
void handle_world_section(const ScenarioValue& section, Scenario& scenario, Resources& resources);
void handle_robot_section(const ScenarioValue& section, Scenario& scenario, Resources& resources);
}  // namespace robot

}  // namespace vtb
