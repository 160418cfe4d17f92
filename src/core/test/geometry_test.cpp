#include "vtb/core/geometry.hpp"

#include <gtest/gtest.h>

namespace vtb {
namespace {

TEST(Pose2, ComposeAndInverse) {
  const Pose2 T_world_robot{1.0, 2.0, std::numbers::pi / 2};
  const Vec2 p_robot{1.0, 0.0};
  const Vec2 p_world = T_world_robot * p_robot;
  EXPECT_NEAR(p_world.x(), 1.0, 1e-12);
  EXPECT_NEAR(p_world.y(), 3.0, 1e-12);
  const Pose2 identity = T_world_robot * T_world_robot.inverse();
  EXPECT_NEAR(identity.x, 0.0, 1e-12);
  EXPECT_NEAR(identity.y, 0.0, 1e-12);
  EXPECT_NEAR(identity.theta, 0.0, 1e-12);
}

TEST(Pose2, WrapAngle) {
  EXPECT_NEAR(wrap_angle(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrap_angle(-std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrap_angle(0.5), 0.5, 1e-15);
}

}  // namespace
}  // namespace vtb
