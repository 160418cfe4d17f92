seed: 1
duration: 5
world:
  generator: dem
  dem:
    path: ../dem/tiny.asc
    pixel_window: {x_offset: 40, y_offset: 0, width: 5, height: 5}
components: []
