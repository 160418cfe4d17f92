# Sweep test: stop.threshold 1 finishes at once, 1000 hangs until the 5 s timeout kills it, and
# source.rate_hz -1 is invalid (the worker exits with status 2).
scenario: sweep-pacing.yaml
seeds: [1]
timeout: 5
rank: {metric: count.count, goal: max}
parameters:
  list:
    - {stop.threshold: 1.0}
    - {stop.threshold: 1000.0}
    - {stop.threshold: 1.0, source.rate_hz: -1}
    - {stop.threshold: 0.5}
