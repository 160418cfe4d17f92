# The stereo chain: render a pair, rectify, the disparity stage against OpenCV's SGBM alone (see stereo_bench.cpp).
vtb_bench(stereo_bench SOURCES stereo_bench.cpp DEPS vtb::perception vtb::sensors vtb::world TBB::tbb)
