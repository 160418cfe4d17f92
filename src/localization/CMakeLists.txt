# vtb_localization: landmark maps (CSV / GeoJSON), a per-class spatial index, resampling, the
# Visual GPS particle filter and its stages (kidnap monitor, pause recovery, range-bias learner,
# turn-rate calibration, ambiguity monitor, candidate search on the local map or on the submap of
# the last metres of driving), the "remote sensing" map made from a simulated world
# (map_from_world), and the IO-board component (localization.visual_gps).

vtb_module(localization
  SOURCES landmark_map.cpp landmark_index.cpp resampling.cpp likelihood.cpp particle_filter.cpp
          kidnap_monitor.cpp pause_recovery.cpp range_bias_learner.cpp turn_rate_calibration.cpp ambiguity_monitor.cpp
          candidate_search.cpp local_submap.cpp
          init_policy.cpp jump_monitor.cpp observation_adapter.cpp
          map_from_world.cpp map_section.cpp odometry_input.cpp visual_gps_component.cpp
  DEPS vtb::core vtb::world vtb::board vtb::sensors TBB::tbb Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json fmt::fmt)

# MRCLAM (UTIAS multi-robot dataset) reader and evaluation, shared by the development tool and
# the data-dependent test.
add_library(vtb_localization_mrclam STATIC tools/mrclam.cpp)
target_include_directories(vtb_localization_mrclam PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(vtb_localization_mrclam PUBLIC vtb::localization PRIVATE fmt::fmt)
vtb_warnings(vtb_localization_mrclam)

# Development tool: runs the filter on MRCLAM and prints a Markdown table (later replaced by the
# recording / replay path).
add_executable(mrclam_eval tools/mrclam_eval.cpp)
target_link_libraries(mrclam_eval PRIVATE vtb_localization_mrclam fmt::fmt TBB::tbb)
vtb_warnings(mrclam_eval)

vtb_unit_test(localization_test
  SOURCES test/landmark_map_test.cpp test/landmark_index_test.cpp test/resampling_test.cpp
          test/particle_filter_test.cpp test/odometry_input_test.cpp test/mrclam_test.cpp test/map_from_world_test.cpp
          test/visual_gps_component_test.cpp test/map_section_test.cpp test/map_to_odom_test.cpp test/kidnap_monitor_test.cpp
          test/pause_recovery_test.cpp test/range_bias_learner_test.cpp test/turn_rate_calibration_test.cpp
          test/ambiguity_monitor_test.cpp test/visual_gps_stages_test.cpp test/global_localization_test.cpp
          test/local_submap_test.cpp
  DEPS vtb::localization vtb_localization_mrclam vtb::record TBB::tbb)
