scenario: ../../../scenarios/board-demo.yaml
rank: {metric: count.rms, goal: min}
parameters:
  grid:
    walk.sigma: [0.1, 0.2]
    walk.sigma_m: [1, 2]
