vtb_module(sensors
  SOURCES types.cpp
  DEPS vtb::board)

vtb_unit_test(sensors_test
  SOURCES test/types_test.cpp
  DEPS vtb::sensors)
