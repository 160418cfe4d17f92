# Visual GPS particle filter: particle-observation likelihood evaluations per second.
if(TARGET vtb_localization)
  vtb_bench(pf_bench SOURCES ${CMAKE_CURRENT_LIST_DIR}/pf_bench.cpp DEPS vtb::localization TBB::tbb)
endif()
