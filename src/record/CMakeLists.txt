# vtb_record: vtb recordings (MCAP files whose channels carry board outputs, on vtb::mcap), the
# recorder, playback, Foxglove views and the dataset importers.

find_package(BZip2 REQUIRED)  # Debian libbz2-dev: .clf.bz2 logs for the CARMEN importer
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)  # PNG / JPEG image views

vtb_module(record
  SOURCES float_text.cpp json_text.cpp payload_text.cpp recording.cpp recorder.cpp recording_frames.cpp playback.cpp foxglove.cpp
          importers/line_parsers.cpp importers/import_support.cpp importers/mrclam.cpp importers/carmen.cpp importers/victoria_park.cpp
  DEPS vtb::core vtb::mcap vtb::board vtb::sensors
  PRIVATE_DEPS fmt::fmt BZip2::BZip2 ${OpenCV_LIBS})
target_include_directories(vtb_record SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

vtb_unit_test(record_test
  SOURCES test/foxglove_test.cpp test/float_text_test.cpp test/json_text_test.cpp test/payload_text_test.cpp
  DEPS vtb::record fmt::fmt ${OpenCV_LIBS})
if(TARGET record_test)
  target_include_directories(record_test SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
vtb_unit_test(importers_test
  SOURCES test/importers_test.cpp
  DEPS vtb::record BZip2::BZip2)
if(TARGET importers_test)
  target_include_directories(importers_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # importers/import_support.hpp
endif()

# libFuzzer harness for the importers' line parsers (clang only; VTB_BUILD_FUZZ is declared in
# src/mcap). The parsers are compiled into the harness with vtb_core alone: no recordings,
# sensors or OpenCV, so the fuzz build stays small.
if(VTB_BUILD_FUZZ)
  add_executable(importer_lines_fuzz fuzz/importer_lines_fuzz.cpp importers/line_parsers.cpp)
  target_link_libraries(importer_lines_fuzz PRIVATE vtb::core fmt::fmt)
  target_compile_options(importer_lines_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(importer_lines_fuzz PRIVATE -fsanitize=fuzzer)
  vtb_warnings(importer_lines_fuzz)
endif()
