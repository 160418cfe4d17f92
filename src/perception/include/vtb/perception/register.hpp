#pragma once
// Registration of the perception module: the components
// perception.laser_tree_detector, perception.laser_rock_detector and perception.merge_landmarks.

namespace vtb {

class Registry;

void register_perception_types(Registry& registry);

}  // namespace vtb
