# vtb_experiment: what a run is scored and shown by — run traces, reports, SVG plots.

find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

vtb_module(experiment
  SOURCES svg_plot.cpp run_trace.cpp report.cpp
  DEPS vtb::board vtb::sensors vtb::perception vtb::world nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt ${OpenCV_LIBS})
target_include_directories(vtb_experiment SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(experiment_test
  SOURCES test/svg_plot_test.cpp test/report_test.cpp
  DEPS vtb::experiment)
