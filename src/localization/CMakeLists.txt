# vtb_localization: landmark maps (CSV / GeoJSON), a per-class spatial index, resampling, the
# Visual GPS particle filter. Components that wrap it for the IO-board come later.

vtb_module(localization
  SOURCES landmark_map.cpp landmark_index.cpp resampling.cpp likelihood.cpp particle_filter.cpp
          odometry_input.cpp
  DEPS vtb::core TBB::tbb Eigen3::Eigen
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
          test/particle_filter_test.cpp test/odometry_input_test.cpp test/mrclam_test.cpp
  DEPS vtb::localization vtb_localization_mrclam TBB::tbb)
