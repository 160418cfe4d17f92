vtb_module(errors
  SOURCES noise_model.cpp error_model.cpp scan_ops.cpp scan_models.cpp sensor_models.cpp register.cpp fit_noise.cpp
  DEPS vtb::board vtb::sensors vtb::record
  PRIVATE_DEPS fmt::fmt)

vtb_unit_test(errors_test
  SOURCES test/noise_model_test.cpp test/scan_models_test.cpp test/sensor_models_test.cpp test/board_chain_test.cpp test/fit_noise_test.cpp
  DEPS vtb::errors)
