vtb_module(errors
  SOURCES noise_model.cpp error_model.cpp scan_ops.cpp scan_models.cpp sensor_models.cpp register.cpp
  DEPS vtb::board vtb::sensors)

vtb_unit_test(errors_test
  SOURCES test/noise_model_test.cpp test/scan_models_test.cpp test/sensor_models_test.cpp test/board_chain_test.cpp
  DEPS vtb::errors)
