vtb_module(perception
  SOURCES circle_fit.cpp laser_detector.cpp tree_detector.cpp rock_detector.cpp merge_landmarks.cpp register.cpp
  DEPS vtb::board vtb::sensors vtb::world vtb::robot
  PRIVATE_DEPS fmt::fmt)

vtb_unit_test(perception_test
  SOURCES test/detectors_test.cpp
  DEPS vtb::perception)
