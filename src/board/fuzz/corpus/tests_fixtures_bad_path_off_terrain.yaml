seed: 1
duration: 5
world:
  generator: flat
  flat: {size_x_m: 40, size_y_m: 40, resolution_m: 0.5}
robot:
  path:
    waypoints:
      - [0, 0]
      - [10, 0]
      - [30, 5]
components: []
