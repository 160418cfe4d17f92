cmake_minimum_required(VERSION 3.25)
project(vtb VERSION 0.1.0 DESCRIPTION "Virtual testbed for planetary rover self-localization" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(VTB_BUILD_TESTS "Build the unit and integration tests" ON)
option(VTB_BUILD_INTEGRATION_TESTS "Build the vtb program and the integration tests in tests/ (with VTB_BUILD_TESTS)" ON)
option(VTB_BUILD_BENCH "Build the Google Benchmark programs" ON)
# Off in a plain configure, so that a user's or a packager's build does not break on a newer
# compiler's warning; the CMake presets (developers) and CI switch it on.
option(VTB_WERROR "Treat warnings as errors on vtb's own targets (the presets and CI set it)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(VtbTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 QUIET CONFIG)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

if(VTB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Version and git revision, baked into the core library (recordings and summaries carry them).
execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                OUTPUT_VARIABLE VTB_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE _git_rc)
if(NOT _git_rc EQUAL 0 OR VTB_GIT_REVISION STREQUAL "")
  set(VTB_GIT_REVISION "unknown")
endif()

# Modules in dependency order (one library target per folder, see ../shared/DESIGN.md).
# VTB_SKIP_MODULES (a ;-list) leaves modules out of a development build.
set(VTB_SKIP_MODULES "" CACHE STRING "modules to leave out of the build (development only)")
foreach(module core board mcap world robot sensors record errors perception localization experiment)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/CMakeLists.txt AND NOT module IN_LIST VTB_SKIP_MODULES)
    add_subdirectory(src/${module})
  endif()
endforeach()
if(VTB_BUILD_INTEGRATION_TESTS OR NOT VTB_BUILD_TESTS)
  add_subdirectory(apps/vtb)
endif()

if(VTB_BUILD_TESTS AND VTB_BUILD_INTEGRATION_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
if(VTB_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
