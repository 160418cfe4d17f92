vtb_module(board
  SOURCES board.cpp component.cpp frames.cpp graph.cpp param.cpp port.cpp registry.cpp scenario.cpp scheduler.cpp types.cpp yaml_input.cpp
          util_components.cpp
  DEPS vtb::core nlohmann_json::nlohmann_json yaml-cpp fmt::fmt)

vtb_unit_test(board_test
  SOURCES test/port_test.cpp test/param_test.cpp test/scenario_test.cpp test/scenario_limits_test.cpp test/schedule_stream_test.cpp test/board_test.cpp
          test/scheduler_test.cpp test/graph_test.cpp test/frames_test.cpp
  DEPS vtb::board)

# libFuzzer harness for the scenario loader and the board check (clang only; `make fuzz`). Only
# core and board are instrumented and built for it: no worlds, sensors or apps.
if(VTB_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VTB_BUILD_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  target_compile_options(vtb_core PRIVATE -fsanitize=fuzzer-no-link)
  target_compile_options(vtb_board PRIVATE -fsanitize=fuzzer-no-link)
  add_executable(scenario_fuzz fuzz/scenario_fuzz.cpp)
  target_link_libraries(scenario_fuzz PRIVATE vtb::board)
  target_compile_options(scenario_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(scenario_fuzz PRIVATE -fsanitize=fuzzer)
  vtb_warnings(scenario_fuzz)
endif()
