# The image error models blur, warp and JPEG-code with OpenCV.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

vtb_module(errors
  SOURCES noise_model.cpp error_model.cpp scan_ops.cpp scan_models.cpp sensor_models.cpp register.cpp fit_noise.cpp
          image_models.cpp tof_models.cpp
  DEPS vtb::board vtb::sensors vtb::record ${OpenCV_LIBS}  # cv::Mat in image_models.hpp
  PRIVATE_DEPS fmt::fmt TBB::tbb)
target_include_directories(vtb_errors SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(errors_test
  SOURCES test/noise_model_test.cpp test/scan_models_test.cpp test/sensor_models_test.cpp test/board_chain_test.cpp test/fit_noise_test.cpp test/image_models_test.cpp test/tof_models_test.cpp
  DEPS vtb::errors)
