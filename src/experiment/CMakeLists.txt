# vtb_experiment: how runs are made, scored, shown and repeated — the run itself (experiment::run:
# scenario, board, recorder, scheduler, summary.json), metrics against the ground truth (pure
# functions and the experiment.localization_metrics component), run traces, report.html, SVG
# plots, and parameter sweeps (spec, worker processes, results, sweep.html).

find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)

vtb_module(experiment
  SOURCES metrics.cpp localization_metrics.cpp detection_score.cpp register.cpp svg_plot.cpp run_trace.cpp report.cpp
          run.cpp sweep_spec.cpp sweep_results.cpp sweep_runner.cpp sweep_html.cpp
  DEPS vtb::board vtb::core vtb::sensors vtb::world nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE_DEPS vtb::errors vtb::localization vtb::record TBB::tbb fmt::fmt ${OpenCV_LIBS})
target_include_directories(vtb_experiment SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(experiment_test
  SOURCES test/metrics_test.cpp test/localization_metrics_test.cpp test/detection_score_test.cpp test/svg_plot_test.cpp test/report_test.cpp
          test/sweep_test.cpp test/run_test.cpp
  DEPS vtb::experiment vtb::record)
