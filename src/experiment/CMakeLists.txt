# vtb_experiment: how runs are made, scored, shown and repeated — the run itself (experiment::run:
# scenario, board, recorder, scheduler, summary.json), metrics against the ground truth (pure
# functions and the experiment.localization_metrics component), run traces, report.html, SVG
# plots, the drawing of the component network (Graphviz), and parameter sweeps (spec, worker
# processes, results, sweep.html).

find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
# Graphviz's library (Debian libgraphviz-dev) lays out the component network in-process; its dot
# layout and core (SVG) plugins are linked in and registered as built-ins (network_svg.cpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GVC REQUIRED IMPORTED_TARGET libgvc)
pkg_get_variable(GVC_LIBDIR libgvc libdir)
find_library(VTB_GVPLUGIN_DOT_LAYOUT gvplugin_dot_layout PATHS ${GVC_LIBDIR}/graphviz NO_DEFAULT_PATH REQUIRED)
find_library(VTB_GVPLUGIN_CORE gvplugin_core PATHS ${GVC_LIBDIR}/graphviz NO_DEFAULT_PATH REQUIRED)

vtb_module(experiment
  SOURCES metrics.cpp localization_metrics.cpp odometry_drift.cpp detection_score.cpp register.cpp svg_plot.cpp run_trace.cpp report.cpp
          network_svg.cpp run.cpp sweep_spec.cpp sweep_results.cpp sweep_runner.cpp sweep_html.cpp
  DEPS vtb::board vtb::core vtb::sensors vtb::world nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE_DEPS vtb::errors vtb::localization vtb::perception vtb::record TBB::tbb fmt::fmt ${OpenCV_LIBS} PkgConfig::GVC ${VTB_GVPLUGIN_DOT_LAYOUT} ${VTB_GVPLUGIN_CORE})
target_include_directories(vtb_experiment SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(experiment_test
  SOURCES test/metrics_test.cpp test/localization_metrics_test.cpp test/odometry_drift_test.cpp test/detection_score_test.cpp test/svg_plot_test.cpp test/report_test.cpp
          test/network_svg_test.cpp
          test/sweep_test.cpp test/run_test.cpp
  DEPS vtb::experiment vtb::record)
