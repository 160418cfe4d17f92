# A short drive with cameras: the Mars traverse's world and rover (first leg, 30 s), a front
# camera (640 x 480 rgb8, 1 Hz), a navigation camera looking down at the ground ahead
# (320 x 240 mono8 with a depth image, 1 Hz) and a time-of-flight camera (160 x 120, 5 Hz; the
# ideal frame and the one through its error models), recorded with their Foxglove views (PNG
# images; depth, distance and amplitude images as 32FC1 RawImages) beside the true pose, so
# Foxglove shows them with no configuration:
#   vtb run scenarios/mars-camera.yaml                   # writes out/mars-camera/recording.mcap
#   vtb log info out/mars-camera/recording.mcap
# The sun is set like the traverse's sun sensor (azimuth 135 deg from north, 40 deg high).
description: Mars camera — 30 s of the traverse with a front camera (rgb), a ground-looking navigation camera (mono + depth) and a time-of-flight camera with its error models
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
  # The method's PMD sensor: a 40 deg time-of-flight camera at 20 MHz (unambiguous range 7.5 m)
  # on the front, 1 m up, looking 20 deg down; its frames through the error models in the order
  # of the light's path (multipath at the rocks' feet, flying pixels at their edges, saturation in
  # the sun, the phase samples' noise, wrap-around of the ground beyond 7.5 m).
  - name: tof_camera
    type: sim.tof_camera
    params: {rate_hz: 5, x_m: 0.75, z_m: 1.0, pitch_rad: 0.35,
             sun_azimuth_rad: 2.35619449, sun_elevation_rad: 0.6981317}
  - name: tof_multipath
    type: error.tof_multipath
  - name: tof_flying_pixels
    type: error.tof_flying_pixels
  - name: tof_saturation
    type: error.tof_saturation
  - name: tof_noise
    type: error.tof_noise
  - name: tof_wrap_around
    type: error.tof_wrap_around
connections:
  - tof_camera.frame -> tof_multipath.in
  - tof_multipath.out -> tof_flying_pixels.in
  - tof_flying_pixels.out -> tof_saturation.in
  - tof_saturation.out -> tof_noise.in
  - tof_noise.out -> tof_wrap_around.in
record:
  file: recording.mcap
  topics: [front_camera.image, nav_camera.image, nav_camera.depth, tof_camera.frame, tof_wrap_around.out, rover.truth]
  images: png
