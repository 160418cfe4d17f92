# Sweep test: without a timeout, the stop.threshold 1000 runs hang until the test kills them.
scenario: sweep-pacing.yaml
seeds: [1, 2]
rank: {metric: count.count, goal: max}
parameters:
  grid:
    stop.threshold: [1.0, 1000.0, 0.5]
