#include <gtest/gtest.h>

#include <cmath>

#include "vtb/localization/map_to_odom.hpp"

namespace vtb::localization {
namespace {

TEST(MapToOdom, ComposedWithTheOdometryPoseGivesTheEstimate) {
  const Pose2 T_map_base{12.0, -3.0, 2.5};
  const Pose2 T_odom_base{4.0, 1.0, -0.7};
  const Pose2 T_map_odom = map_to_odom(T_map_base, T_odom_base);
  const Pose2 back = T_map_odom * T_odom_base;
  EXPECT_NEAR(back.x, T_map_base.x, 1e-12);
  EXPECT_NEAR(back.y, T_map_base.y, 1e-12);
  EXPECT_NEAR(wrap_angle(back.theta - T_map_base.theta), 0.0, 1e-12);
  // By hand: the odom origin lies where the estimate minus the odometry's own motion puts it.
  // Heading: 2.5 - (-0.7) = 3.2 rad; position: (12, -3) - R(3.2) (4, 1).
  EXPECT_NEAR(T_map_odom.theta, wrap_angle(3.2), 1e-12);
  EXPECT_NEAR(T_map_odom.x, 12.0 - (std::cos(3.2) * 4.0 - std::sin(3.2) * 1.0), 1e-12);
  EXPECT_NEAR(T_map_odom.y, -3.0 - (std::sin(3.2) * 4.0 + std::cos(3.2) * 1.0), 1e-12);
  // With the odometry at its origin, the odom frame is the estimate.
  EXPECT_EQ(map_to_odom(T_map_base, Pose2{}), T_map_base);
}

}  // namespace
}  // namespace vtb::localization
