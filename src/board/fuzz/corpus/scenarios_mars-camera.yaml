# A short drive with cameras: the Mars traverse's world and rover (first leg, 30 s), a front
# camera (640 x 480 rgb8, 1 Hz) and a navigation camera looking down at the ground ahead
# (320 x 240 mono8 with a depth image, 1 Hz), recorded with their Foxglove views (PNG images; the depth
# image as a 32FC1 RawImage) beside the true pose, so Foxglove shows them with no configuration:
#   vtb run scenarios/mars-camera.yaml                   # writes out/mars-camera/recording.mcap
#   vtb log info out/mars-camera/recording.mcap
# The sun is set like the traverse's sun sensor (azimuth 135 deg from north, 40 deg high).
description: Mars camera — 30 s of the traverse with a front camera (rgb) and a ground-looking navigation camera (mono + depth)
seed: 42
duration: 30
world:
  generator: mars
  mars:
    size_x_m: 256
    size_y_m: 256
    resolution_m: 0.25
    relief: {amplitude_m: 1.5, wavelength_m: 64, octaves: 7, hurst: 0.8}
    hills: {count: 3}
    craters: {density_per_m2: 2.0e-3, min_diameter_m: 1.0, max_diameter_m: 40}
    rocks: {k: 0.06, min_diameter_m: 0.1, max_diameter_m: 3.0}
robot:
  name: rover
  rate_hz: 100
  speed_mps: 0.5
  track_width_m: 1.2
  wheelbase_m: 1.4
  stop_run_at_end: true
  control: {lookahead_m: 2.5, max_yaw_rate_radps: 0.4, goal_tolerance_m: 0.5}
  slip: {soil_friction: 0.55, shear_slip: 0.08, rolling_resistance: 0.05, yaw_slip: 0.05, lateral_gain: 0.2}
  path:
    pattern: lawnmower
    origin: [-80, -40]
    length_m: 160
    spacing_m: 40
    legs: 2
components:
  - name: front_camera
    type: sim.camera
    params: {rate_hz: 1, width_px: 640, height_px: 480, hfov_rad: 1.0472, encoding: rgb8,
             x_m: 0.7, z_m: 1.5, pitch_rad: 0.15, far_m: 300, haze_per_m: 0.004,
             sun_azimuth_rad: 2.35619449, sun_elevation_rad: 0.6981317}
  - name: nav_camera
    type: sim.camera
    params: {rate_hz: 1, width_px: 320, height_px: 240, hfov_rad: 1.2, encoding: mono8, depth: true,
             x_m: 0.7, z_m: 1.5, pitch_rad: 0.7, far_m: 50,
             sun_azimuth_rad: 2.35619449, sun_elevation_rad: 0.6981317}
record:
  file: recording.mcap
  topics: [front_camera.image, nav_camera.image, nav_camera.depth, rover.truth]
  images: png
