# Global localization on Mars (256 m, lidar rock detections): uniform over the map, no GPS and no
# compass, the candidate search on, the fix given only when the evidence says converged.
# Targets: >= 19 of 20 with a correct fix (<= 1 m) within 60 s of driving, none converged on a
# wrong pose (> 5 m) for more than 10 s. Not met today: see docs/visual-gps.md.
#   vtb sweep sweeps/global-init-mars.yaml --out out/global-init-mars --jobs 2
description: Mars — global initialization without priors, candidate search + evidence, 20 seeds
scenario: ../scenarios/mars-traverse.yaml
duration: 60
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20]
timeout: 600
rank: {metric: longest_wrong_converged_s, goal: min}
parameters:
  list:
    - {visual_gps.init: uniform, visual_gps.candidate_search: true, visual_gps.require_evidence: true,
       visual_gps.evidence_lost_after: 20}
