# Recording write throughput (lz4, zstd, none) and replay speed of a laser-only log.
vtb_bench(record_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/record_bench.cpp DEPS vtb::record vtb::sensors)
