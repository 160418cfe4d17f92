vtb_module(perception
  SOURCES landmarks.cpp
  DEPS vtb::board vtb::sensors)

vtb_unit_test(perception_test
  SOURCES test/landmarks_test.cpp
  DEPS vtb::perception)
