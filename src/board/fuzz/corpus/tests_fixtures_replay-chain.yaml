# The downstream chain of record-demo.yaml without its sources: `walk.out` and `offset.out` come
# from a recording (vtb replay), so gain.out and sum.out must come out as in the original run.
seed: 21
duration: 4
components:
  - name: gain
    type: util.gain
    params: {gain: 2.0}
  - name: sum
    type: util.sum
connections:
  - walk.out -> gain.in
  - gain.out -> sum.a
  - offset.out -> sum.b
schedule:
  - at: 2
    set: {gain.gain: -1.0}
