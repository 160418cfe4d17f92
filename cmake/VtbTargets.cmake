# Helpers that give every vtb target the same warnings, include layout and test wiring.

function(vtb_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual
                                           -Wconversion -Wno-sign-conversion -Wimplicit-fallthrough)
  if(VTB_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# vtb_module(NAME SOURCES a.cpp ... DEPS vtb::core ... [PRIVATE_DEPS ...])
# One library target per folder under src/: target vtb_NAME, alias vtb::NAME, headers in include/.
function(vtb_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(vtb_${name} ${ARG_SOURCES})
  add_library(vtb::${name} ALIAS vtb_${name})
  target_include_directories(vtb_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(vtb_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  vtb_warnings(vtb_${name})
endfunction()

# vtb_unit_test(NAME SOURCES ... DEPS ...): a GoogleTest executable registered with CTest.
# Tests get VTB_SOURCE_DIR so they can find scenarios and fixtures without relying on the cwd.
function(vtb_unit_test name)
  if(NOT VTB_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE VTB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             VTB_BINARY_DIR="${PROJECT_BINARY_DIR}")
  vtb_warnings(${name})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
  # A test that calls GTEST_SKIP() (e.g. because optional real data is missing) reports "skipped"
  # to CTest instead of "passed".
  gtest_discover_tests(${name} PROPERTIES LABELS ${ARG_LABEL} SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
                       DISCOVERY_TIMEOUT 60)
endfunction()
