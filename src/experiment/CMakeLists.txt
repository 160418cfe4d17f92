vtb_module(experiment
  SOURCES sweep_spec.cpp sweep_results.cpp sweep_runner.cpp sweep_html.cpp
  DEPS vtb::board vtb::core nlohmann_json::nlohmann_json yaml-cpp fmt::fmt)

vtb_unit_test(experiment_sweep_test
  SOURCES test/sweep_test.cpp
  DEPS vtb::experiment)
