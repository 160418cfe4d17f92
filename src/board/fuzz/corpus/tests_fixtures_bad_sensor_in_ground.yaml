seed: 1
duration: 5
world:
  generator: flat
  flat: {size_x_m: 40, size_y_m: 40, resolution_m: 0.5}
robot:
  path: {pattern: line, from: [0, 0], to: [10, 0]}
components:
  - name: laser
    type: sim.laser_2d
    params: {z_m: -0.3}
