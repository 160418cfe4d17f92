# Laser sensor component vs bare Embree (see laser_bench.cpp).
find_package(embree 3 REQUIRED)
vtb_bench(laser_bench SOURCES laser_bench.cpp DEPS vtb::sensors vtb::world embree TBB::tbb)
