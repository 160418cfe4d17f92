#pragma once
// The map -> odom transform a localization implies (ROS REP 105): the localization estimates
// T_map_base; the dead reckoning it used gives T_odom_base at the same instant; the odom frame
// then lies in the map at
//   T_map_odom = T_map_base · T_odom_base⁻¹,   so that   T_map_odom · T_odom_base = T_map_base.
// The Visual GPS publishes it (port map_odom) for the recording's transform tree.

#include "vtb/core/geometry.hpp"

namespace vtb::localization {

[[nodiscard]] inline Pose2 map_to_odom(const Pose2& T_map_base, const Pose2& T_odom_base) {
  return T_map_base * T_odom_base.inverse();
}

}  // namespace vtb::localization
