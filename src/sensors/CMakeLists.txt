vtb_module(sensors
  SOURCES types.cpp landmarks.cpp filter_statistics.cpp sim/mounted.cpp sim/laser.cpp sim/motion.cpp sim/pose_sensors.cpp sim/camera.cpp sim/stereo_camera.cpp sim/tof_camera.cpp
  DEPS vtb::board vtb::world vtb::robot
  PRIVATE_DEPS fmt::fmt TBB::tbb)

vtb_unit_test(sensors_test
  SOURCES test/types_test.cpp test/landmarks_test.cpp test/sim_test.cpp test/camera_test.cpp
  DEPS vtb::sensors)
