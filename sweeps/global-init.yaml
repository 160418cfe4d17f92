# Global localization at three stand sizes (issue: never confidently wrong, at any map size): the
# forest stand of 200 m, 400 m and 1000 m, position unknown, heading within 3 sigma of the compass,
# no GPS; the candidate search on and the fix given only when the evidence says converged (as the
# scenario has them).
# 20 seeds each (20 stands and map errors). Targets: >= 19 of 20 with a correct fix (<= 0.5 m,
# metrics.correct_fix_m) within 10 s, none converged on a wrong pose for more than 2 s (metrics
# time_to_correct_fix_s, wrong_converged_s, longest_wrong_converged_s, visual_gps_time_ambiguous_s
# in results.csv).
#   vtb sweep sweeps/global-init.yaml --out out/global-init --jobs 2      (about 6 min on 2 cores)
# Mars without priors: sweeps/global-init-mars.yaml.
description: Forest — global initialization at 200 m, 400 m and 1000 m, candidate search + evidence, 20 seeds
scenario: ../scenarios/forest.yaml
duration: 15
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
timeout: 600
rank: {metric: longest_wrong_converged_s, goal: min}
parameters:
  list:
    - {world.forest.size_x_m: 200, world.forest.size_y_m: 200, metrics.correct_fix_m: 0.5}
    - {world.forest.size_x_m: 400, world.forest.size_y_m: 400, metrics.correct_fix_m: 0.5}
    - {world.forest.size_x_m: 1000, world.forest.size_y_m: 1000, metrics.correct_fix_m: 0.5}
