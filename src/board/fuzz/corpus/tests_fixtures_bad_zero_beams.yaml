seed: 1
duration: 5
world:
  generator: flat
robot:
  path: {pattern: line, from: [0, 0], to: [10, 0]}
components:
  - name: laser
    type: sim.laser_2d
    params:
      beams: 0
