# vtb_experiment: metrics against the ground truth (pure functions and the
# experiment.localization_metrics component); runs, sweeps and reports come later.

vtb_module(experiment
  SOURCES metrics.cpp localization_metrics.cpp register.cpp
  DEPS vtb::board vtb::sensors
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)

vtb_unit_test(experiment_test
  SOURCES test/metrics_test.cpp test/localization_metrics_test.cpp
  DEPS vtb::experiment)
