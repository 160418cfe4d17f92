# A small camera recording for the interoperability and recording tests: a 3 s drive over a small
# Mars patch with a 64 x 48 rgb camera and its depth image at 5 Hz. The tests replace
# @COMPRESSION@ (zstd | lz4 | none) and @IMAGES@ (raw | png | jpeg: the Foxglove image view).
seed: 5
duration: 3
world:
  generator: mars
  mars:
    size_x_m: 48
    size_y_m: 48
    resolution_m: 0.5
    craters: {density_per_m2: 2.0e-3, min_diameter_m: 1.0, max_diameter_m: 8}
    rocks: {k: 0.08, min_diameter_m: 0.2, max_diameter_m: 1.5}
robot:
  name: rover
  rate_hz: 50
  speed_mps: 0.5
  path:
    pattern: lawnmower
    origin: [-10, 0]
    length_m: 20
    spacing_m: 5
    legs: 1
components:
  - name: camera
    type: sim.camera
    params: {rate_hz: 5, width_px: 64, height_px: 48, depth: true, x_m: 0.5, z_m: 1.4, pitch_rad: 0.2, far_m: 100}
record:
  file: recording.mcap
  compression: @COMPRESSION@
  images: @IMAGES@
  chunk_s: 0.5
