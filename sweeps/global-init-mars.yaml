# Global localization on Mars (256 m, lidar rock detections): uniform over the map, no GPS and no
# compass. The scenario's candidate search on the rocks of the last 15 m of driving and its
# evidence state (the fix only when converged) as they are; the second set searches for longer
# before it first tracks (25 local maps instead of 10) and seeds candidates on every one of them.
# Targets: >= 19 of 20 with a correct fix (<= 1 m, metrics.correct_fix_m) within 60 s of
# driving, none converged on a wrong pose (> 5 m) for more than 10 s. Not met in full today (16-17
# of 20; never wrong): see docs/visual-gps.md.
#   vtb sweep sweeps/global-init-mars.yaml --out out/global-init-mars --jobs 2   (about 3 min on 2 cores)
description: Mars — global initialization without priors, candidate search on a 15 m submap + evidence, 20 seeds
scenario: ../scenarios/mars-traverse.yaml
duration: 60
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
timeout: 600
rank: {metric: longest_wrong_converged_s, goal: min}
parameters:
  list:
    - {visual_gps.init: uniform, metrics.correct_fix_m: 1.0}
    - {visual_gps.init: uniform, metrics.correct_fix_m: 1.0, visual_gps.min_global_iterations: 25,
       visual_gps.candidate_search_iterations: 100000}
