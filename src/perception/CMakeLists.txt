vtb_module(perception
  SOURCES landmarks.cpp circle_fit.cpp laser_detector.cpp tree_detector.cpp rock_detector.cpp detection_score.cpp merge_landmarks.cpp register.cpp
  DEPS vtb::board vtb::sensors vtb::world vtb::robot
  PRIVATE_DEPS fmt::fmt)

vtb_unit_test(perception_test
  SOURCES test/landmarks_test.cpp test/detectors_test.cpp test/detection_score_test.cpp
  DEPS vtb::perception)
