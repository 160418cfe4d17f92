# sim.camera and sim.tof_camera frames, and the ToF error models, on the default Mars world (see camera_bench.cpp).
vtb_bench(camera_bench SOURCES camera_bench.cpp DEPS vtb::sensors vtb::errors vtb::world TBB::tbb)
