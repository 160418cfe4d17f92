# sim.camera frame rendering on the default Mars world (see camera_bench.cpp).
vtb_bench(camera_bench SOURCES camera_bench.cpp DEPS vtb::sensors vtb::world TBB::tbb)
