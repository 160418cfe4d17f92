# For the sweep tests: a run paced to the wall clock (realtime_factor 1) that lasts 600 s unless
# stop.threshold is below the constant's value (then it stops at its first sample). A sweep over
# stop.threshold thus has runs that finish at once and runs that "hang" until killed.
description: sweep test fixture — a wall-clock-paced run that stops at once or hangs
seed: 1
duration: 600
realtime_factor: 1
components:
  - name: source
    type: util.constant
    params: {value: 1.5, rate_hz: 10}
  - name: count
    type: util.counter
  - name: stop
    type: util.stop_when
    params: {threshold: 1.0}
connections:
  - source.out -> count.in
  - source.out -> stop.in
