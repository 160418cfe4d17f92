# Global localization: time to a correct fix and memory against the map's size, the candidate
# search against uniform particles in the same run.
if(TARGET vtb_localization)
  vtb_bench(global_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/global_bench.cpp DEPS vtb::localization TBB::tbb)
  target_include_directories(global_bench PRIVATE ${PROJECT_SOURCE_DIR}/src/localization/test)
endif()
