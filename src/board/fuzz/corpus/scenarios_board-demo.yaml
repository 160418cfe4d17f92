# A scenario of the board alone: signal sources, a filter chain and a runtime parameter change.
description: IO-board demo (no world) — random walk through a gain, summed with a constant
seed: 7
duration: 20
components:
  - name: walk
    type: util.random_walk
    params: {sigma: 0.1, rate_hz: 50}
  - name: offset
    type: util.constant
    params: {value: 1.5, rate_hz: 1}
  - name: gain
    type: util.gain
    params: {gain: 2.0}
  - name: sum
    type: util.sum
  - name: count
    type: util.counter
connections:
  - walk.out -> gain.in
  - gain.out -> sum.a
  - offset.out -> sum.b
  - sum.out -> count.in
schedule:
  - at: 10
    set: {gain.gain: 0.5}
