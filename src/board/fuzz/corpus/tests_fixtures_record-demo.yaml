# Recorded by the interoperability and determinism tests; @COMPRESSION@ is replaced by the test.
seed: 21
duration: 4
components:
  - name: walk
    type: util.random_walk
    params: {sigma: 0.2, rate_hz: 100}
  - name: gain
    type: util.gain
    params: {gain: 2.0}
  - name: sum
    type: util.sum
  - name: offset
    type: util.constant
    params: {value: 1.5, rate_hz: 3}
connections:
  - walk.out -> gain.in
  - gain.out -> sum.a
  - offset.out -> sum.b
schedule:
  - at: 2
    set: {gain.gain: -1.0}
record:
  file: recording.mcap
  compression: @COMPRESSION@
  chunk_s: 0.5
