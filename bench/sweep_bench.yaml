# The sweep of bench/sweep_bench (speed-up of `vtb sweep --jobs 2` over --jobs 1): 8 runs of a
# 10 s piece of the Mars traverse (world generation + 10 s of sim, ~3 s each on one core).
description: sweep speed-up benchmark — 8 short Mars traverse runs
scenario: ../scenarios/mars-traverse.yaml
duration: 10
seeds: [1, 2, 3, 4]
rank: {metric: real_time_factor, goal: max}
parameters:
  grid:
    laser_noise.sigma_m: [0.01, 0.02]
