# Integration and end-to-end tests (unit tests live beside their code in src/<module>/test/).

vtb_unit_test(cli_test SOURCES cli/cli_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(cli_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(cli_test vtb)

# Outputs that are inputs are refused; killed runs leave partial files, never half-written names.
vtb_unit_test(outputs_test SOURCES cli/outputs_test.cpp DEPS vtb::experiment LABEL integration)
target_compile_definitions(outputs_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(outputs_test vtb)

# `vtb import` on hand-made files: an output that is an input, bad bytes, absurd numbers, empty files.
vtb_unit_test(import_cli_test SOURCES cli/import_cli_test.cpp LABEL integration)
target_compile_definitions(import_cli_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(import_cli_test vtb)

# `vtb validate --graph` for every shipped scenario, and docs/networks.md against scripts/draw-networks.
vtb_unit_test(validate_graph_test SOURCES cli/validate_graph_test.cpp LABEL integration)
target_compile_definitions(validate_graph_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(validate_graph_test vtb)

# `vtb map from-world`: its maps are read back by the localization module's reader.
vtb_unit_test(stereo_command_test SOURCES cli/stereo_command_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(stereo_command_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(stereo_command_test vtb)
vtb_unit_test(map_command_test SOURCES cli/map_command_test.cpp DEPS vtb::localization LABEL integration)
target_compile_definitions(map_command_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(map_command_test vtb)

# A vtb recording read by the official MCAP readers, for each chunk compression.
foreach(compression zstd lz4 none)
  add_test(NAME interop_vtb_recording_${compression}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interop/vtb_recording_check.sh $<TARGET_FILE:vtb> ${compression}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/interop)
  set_tests_properties(interop_vtb_recording_${compression} PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
# A camera recording (sim.camera, tests/fixtures/record-camera.yaml) with each Foxglove image view,
# one compression each: foxglove.RawImage / CompressedImage as the official readers see them.
foreach(pair zstd:raw lz4:png none:jpeg)
  string(REPLACE ":" ";" pair_list ${pair})
  list(GET pair_list 0 compression)
  list(GET pair_list 1 images)
  add_test(NAME interop_vtb_camera_${images}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interop/vtb_recording_check.sh $<TARGET_FILE:vtb> ${compression}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/interop record-camera ${images})
  set_tests_properties(interop_vtb_camera_${images} PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 120)
endforeach()

vtb_unit_test(recording_test SOURCES record/recording_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(recording_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(recording_test vtb)

# Modules include only the modules below them (docs/architecture.md).
add_test(NAME layering COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-layering ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS unit)

# Every shipped scenario: same seed -> the same recorded bytes, with 1 and 2 threads.
vtb_unit_test(determinism_test SOURCES record/determinism_test.cpp LABEL integration)
target_compile_definitions(determinism_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(determinism_test vtb)

# The simulation scenarios (Mars traverse, forest) and their bad-input fixtures through `vtb`.
vtb_unit_test(stereo_pipeline_test SOURCES sim/stereo_pipeline_test.cpp
              DEPS vtb::perception vtb::errors vtb::sensors vtb::world vtb::robot LABEL integration)
# Stereo visual odometry on real sequences (KITTI, EuRoC; skipped without VTB_DATA_DIR's data).
vtb_unit_test(stereo_vo_test SOURCES vo/stereo_vo_test.cpp DEPS vtb::perception vtb::experiment LABEL integration)
vtb_unit_test(sim_scenarios_test SOURCES sim/sim_scenarios_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(sim_scenarios_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(sim_scenarios_test vtb)

# Real data sets (VTB_DATA_DIR, else ../shared/data): `vtb import` + `vtb fit-noise`; skipped without the data.
find_package(BZip2 REQUIRED)
vtb_unit_test(real_data_import_test SOURCES data/real_data_import_test.cpp
              DEPS vtb::record vtb::sensors vtb::perception BZip2::BZip2 nlohmann_json::nlohmann_json LABEL integration)
if(TARGET real_data_import_test)
  target_compile_definitions(real_data_import_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
  add_dependencies(real_data_import_test vtb)
endif()

# report.html / metrics.csv of `vtb run`, opened in headless Chromium (skipped without it).
vtb_unit_test(report_test SOURCES report/report_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(report_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(report_test vtb)

# `vtb sweep`: quick.yaml, failed/killed workers, resume, shards + merge, bad files, sweep.html in Chromium.
if(TARGET vtb_experiment)
  vtb_unit_test(sweep_e2e_test SOURCES sweep/sweep_e2e_test.cpp DEPS vtb::experiment nlohmann_json::nlohmann_json
                LABEL integration)
  target_compile_definitions(sweep_e2e_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
  add_dependencies(sweep_e2e_test vtb)
endif()

# MRCLAM through the board (vtb import + vtb replay with scenarios/mrclam*.yaml) against the Vicon
# truth; skipped without the data. Test names start with "Mrclam." (left out by the ASan preset).
vtb_unit_test(mrclam_replay_test SOURCES data/mrclam_replay_test.cpp
              DEPS vtb::record vtb::localization fmt::fmt LABEL integration)
if(TARGET mrclam_replay_test)
  target_compile_definitions(mrclam_replay_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
  add_dependencies(mrclam_replay_test vtb)
endif()

# The recording's transform tree: every Foxglove view's frame_id in it, for every shipped scenario
# and an MRCLAM replay (skipped without the data); a replay's detectors use the recorded mounts.
vtb_unit_test(frame_tree_test SOURCES record/frame_tree_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(frame_tree_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(frame_tree_test vtb)

# The exit-status rule (README "Exit status") for every command on damaged or invalid input.
vtb_unit_test(cli_exit_status_test SOURCES cli/exit_status_test.cpp DEPS nlohmann_json::nlohmann_json LABEL integration)
target_compile_definitions(cli_exit_status_test PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>")
add_dependencies(cli_exit_status_test vtb)
