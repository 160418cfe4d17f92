find_package(OpenCV REQUIRED COMPONENTS core)  # cv::FileStorage: stereo calibration files

vtb_module(perception
  SOURCES circle_fit.cpp laser_detector.cpp tree_detector.cpp rock_detector.cpp merge_landmarks.cpp register.cpp
          stereo_calibration.cpp
  DEPS vtb::board vtb::sensors vtb::world vtb::robot
  PRIVATE_DEPS fmt::fmt ${OpenCV_LIBS})
target_include_directories(vtb_perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(perception_test
  SOURCES test/detectors_test.cpp test/stereo_calibration_test.cpp
  DEPS vtb::perception)
