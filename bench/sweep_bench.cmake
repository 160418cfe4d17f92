# `vtb sweep` speed-up: the same sweep with --jobs 1 and --jobs 2 (worker processes of bin/vtb).
if(TARGET vtb_experiment)
  vtb_bench(sweep_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/sweep_bench.cpp DEPS vtb::experiment)
  target_compile_definitions(sweep_bench PRIVATE VTB_EXECUTABLE="$<TARGET_FILE:vtb>" VTB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                 VTB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(sweep_bench vtb)
endif()
