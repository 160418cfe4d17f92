# vtb_mcap: the MCAP codec alone (written from the public specification, https://mcap.dev/spec):
# records, CRC, chunk compression, the indexed and the stream reader, the writer, recovery of
# truncated recordings. It knows no board types; src/record builds vtb recordings on it.

find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)

vtb_module(mcap
  SOURCES records.cpp crc32.cpp serialize.cpp parse.cpp byte_source.cpp compression.cpp writer.cpp
          reader_common.cpp indexed_reader.cpp stream_reader.cpp summary.cpp recover.cpp
  DEPS vtb::core
  PRIVATE_DEPS fmt::fmt PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB)

# White-box tests craft hostile records with the internal serializer (the headers beside this file).
vtb_unit_test(mcap_test
  SOURCES test/mcap_test.cpp
  DEPS vtb::mcap fmt::fmt PkgConfig::ZLIB)
if(TARGET mcap_test)
  target_include_directories(mcap_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# Test helper: writes N messages on 3 topics with a chosen compression (interop test, fuzz seeds).
add_executable(mcap_sample_writer tools/mcap_sample_writer.cpp)
target_link_libraries(mcap_sample_writer PRIVATE vtb::mcap fmt::fmt)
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
