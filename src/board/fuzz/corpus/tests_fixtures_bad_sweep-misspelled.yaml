scenario: ../../../scenarios/board-demo.yaml
rank: {metric: count.rms, goal: min}
paramters:
  grid: {walk.sigma: [0.1, 0.2]}
