# vtb_record: MCAP writer/reader (written from the public specification, https://mcap.dev/spec),
# recovery of truncated recordings. Recorder, playback and importers build on it.

find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
find_package(BZip2 REQUIRED)  # Debian libbz2-dev: .clf.bz2 logs for the CARMEN importer
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)  # PNG / JPEG image views

# The MCAP format alone (no board types): small, and all the fuzzer needs.
add_library(vtb_mcap mcap_io.cpp mcap_compression.cpp mcap_writer.cpp mcap_reader.cpp mcap_recover.cpp)
add_library(vtb::mcap ALIAS vtb_mcap)
target_include_directories(vtb_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vtb_mcap PUBLIC vtb::core PRIVATE fmt::fmt PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB)
vtb_warnings(vtb_mcap)

vtb_module(record
  SOURCES recording.cpp recorder.cpp recording_frames.cpp playback.cpp foxglove.cpp
          importers/import_support.cpp importers/mrclam.cpp importers/carmen.cpp importers/victoria_park.cpp
  DEPS vtb::core vtb::mcap vtb::board vtb::sensors
  PRIVATE_DEPS fmt::fmt BZip2::BZip2 ${OpenCV_LIBS})
target_include_directories(vtb_record SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(mcap_test
  SOURCES test/mcap_test.cpp test/foxglove_test.cpp
  DEPS vtb::record)
vtb_unit_test(importers_test
  SOURCES test/importers_test.cpp
  DEPS vtb::record BZip2::BZip2)
if(TARGET importers_test)
  target_include_directories(importers_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # importers/import_support.hpp
endif()

if(TARGET mcap_test)
  # White-box tests craft hostile records with the internal serializer.
  target_include_directories(mcap_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(mcap_test PRIVATE fmt::fmt ${OpenCV_LIBS})
  target_include_directories(mcap_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()

# Test helper: writes N messages on 3 topics with a chosen compression (interop test, fuzz seeds).
add_executable(mcap_sample_writer tools/mcap_sample_writer.cpp)
target_link_libraries(mcap_sample_writer PRIVATE vtb::record)
vtb_warnings(mcap_sample_writer)

# Interoperability with the official TypeScript readers (@mcap/core): needs `npm ci` at the repo
# root; reports SKIPPED (exit code 77) when node or node_modules is missing.
if(VTB_BUILD_TESTS)
  foreach(compression zstd lz4 none)
    add_test(NAME mcap_interop_${compression}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/interop_check.sh $<TARGET_FILE:mcap_sample_writer>
                     ${compression} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/interop)
    set_tests_properties(mcap_interop_${compression} PROPERTIES LABELS interop SKIP_RETURN_CODE 77 TIMEOUT 120)
  endforeach()
endif()

# libFuzzer harness over both readers; clang only.
option(VTB_BUILD_FUZZ "Build the libFuzzer harness for the MCAP readers (clang only)" OFF)
if(VTB_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VTB_BUILD_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # Coverage feedback from the library; sanitizers come from CMAKE_CXX_FLAGS (see the harness).
  target_compile_options(vtb_mcap PRIVATE -fsanitize=fuzzer-no-link)
  add_executable(mcap_reader_fuzz fuzz/mcap_reader_fuzz.cpp)
  target_link_libraries(mcap_reader_fuzz PRIVATE vtb::mcap)
  target_compile_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer)
  vtb_warnings(mcap_reader_fuzz)
endif()
