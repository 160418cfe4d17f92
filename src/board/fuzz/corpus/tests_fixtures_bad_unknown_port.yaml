seed: 1
duration: 3
components:
  - name: walk
    type: util.random_walk
  - name: g
    type: util.gain
connections:
  - walk.out -> g.input
