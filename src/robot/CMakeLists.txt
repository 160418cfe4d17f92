vtb_module(robot
  SOURCES types.cpp rover.cpp rover_component.cpp sections.cpp
  DEPS vtb::board vtb::world Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt)

vtb_unit_test(robot_test
  SOURCES test/rover_test.cpp
  DEPS vtb::robot)
