# Google Benchmark programs. `make bench` builds and runs them all.
# vtb_bench(NAME SOURCES ... DEPS ...) adds one; modules may add theirs in a NAME.cmake beside this file.

function(vtb_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  vtb_warnings(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  set_property(GLOBAL APPEND PROPERTY VTB_BENCHMARKS ${name})
endfunction()

vtb_bench(board_bench SOURCES board_bench.cpp DEPS vtb::board)

file(GLOB _vtb_bench_parts ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part IN LISTS _vtb_bench_parts)
  include(${part})
endforeach()
