# Global initialization of the Visual GPS over the whole forest stand (200 m x 200 m, ~3000 trees,
# position unknown, heading within 3 sigma of the compass), 20 seeds (20 different stands and map
# errors) x two particle counts. The issue's target: converged within 5 s of sim time on >= 19 of
# 20 seeds; ranked by the final error (a wrong convergence shows up as tens of metres).
#   vtb sweep sweeps/forest-global-init.yaml --out out/forest-init --jobs 2
description: Forest — global initialization over the whole stand, particle count x 20 seeds
scenario: ../scenarios/forest.yaml
duration: 6
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
timeout: 300
rank: {metric: final_error_m, goal: min}
parameters:
  grid:
    visual_gps.global_particles: [50000, 200000]
