# Stereo visual odometry on a rendered Mars sequence, against OpenCV's own pieces (see vo_bench.cpp).
vtb_bench(vo_bench SOURCES vo_bench.cpp DEPS vtb::perception vtb::sensors vtb::world TBB::tbb)
