# cv::FileStorage (stereo calibration files), stereoRectify / remap (rectification), StereoSGBM
# (disparity), imdecode / imencode (disparity files), corners, pyramidal Lucas-Kanade and PnP
# (visual odometry); the tests read
# and match images.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs features2d video)

vtb_module(perception
  SOURCES circle_fit.cpp local_ground.cpp laser_detector.cpp tree_detector.cpp rock_detector.cpp merge_landmarks.cpp register.cpp
          stereo_calibration.cpp stereo_rectifier.cpp stereo_matcher.cpp stereo_disparity.cpp stereo_detector.cpp
          stereo_tree_detector.cpp stereo_rock_detector.cpp stereo_vo.cpp stereo_pair_input.cpp stereo_vo_component.cpp
  DEPS vtb::board vtb::sensors vtb::world vtb::robot ${OpenCV_LIBS}  # cv::Mat in stereo_rectifier.hpp
  PRIVATE_DEPS fmt::fmt)
target_include_directories(vtb_perception SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(perception_test
  SOURCES test/detectors_test.cpp test/stereo_calibration_test.cpp test/stereo_rectifier_test.cpp test/stereo_matcher_test.cpp test/stereo_disparity_test.cpp test/stereo_tree_detector_test.cpp
          test/stereo_rock_detector_test.cpp
  DEPS vtb::perception ${OpenCV_LIBS})
