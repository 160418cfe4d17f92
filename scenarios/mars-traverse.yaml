# The default scenario: a rover traverse over procedural Mars terrain with ideal sensors.
# 256 m x 256 m at 0.25 m (craters, Golombek-Rapp rocks), a 360 m lawnmower traverse at 0.5 m/s,
# 2D and 3D laser, wheel odometry, IMU, sun sensor and inclinometer.
#   vtb run scenarios/mars-traverse.yaml                  # the whole traverse (~12 min of sim time)
#   vtb run scenarios/mars-traverse.yaml --duration 30    # a shorter piece
#   vtb world export scenarios/mars-traverse.yaml -o landmarks.geojson
description: Mars traverse — 360 m over cratered, rocky terrain with 2D/3D laser, odometry, IMU and sun sensor
seed: 42
duration: 800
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
  rate_hz: 100                 # physics rate: the truth and wheel encoders are published at it
  speed_mps: 0.5
  track_width_m: 1.2
  wheelbase_m: 1.4
  stop_run_at_end: true
  control: {lookahead_m: 2.5, max_yaw_rate_radps: 0.4, goal_tolerance_m: 0.5}
  slip: {soil_friction: 0.55, shear_slip: 0.08, rolling_resistance: 0.05, yaw_slip: 0.05, lateral_gain: 0.2}
  path:
    pattern: lawnmower         # legs along heading_rad, stepping left by spacing_m
    origin: [-80, -40]
    length_m: 160
    spacing_m: 40
    legs: 2
components:
  - name: laser_front
    type: sim.laser_2d
    params: {rate_hz: 10, beams: 721, fov_rad: 4.71238898, min_range_m: 0.1, max_range_m: 30,
             x_m: 0.7, z_m: 0.6, pitch_rad: 0.05}
  - name: lidar
    type: sim.laser_3d
    params: {rate_hz: 5, layers: 16, columns: 900, elevation_min_rad: -0.2618, elevation_max_rad: 0.2618,
             min_range_m: 0.5, max_range_m: 100, z_m: 1.6}
  - name: odometry
    type: sim.odometry
    params: {rate_hz: 20}
  - name: imu
    type: sim.imu
    params: {rate_hz: 100, z_m: 0.4, gravity_mps2: 3.72076}
  - name: sun_sensor
    type: sim.sun_sensor
    params: {rate_hz: 1, z_m: 1.2, sun_azimuth_rad: 2.35619449, sun_elevation_rad: 0.6981317}
  - name: inclinometer
    type: sim.inclinometer
    params: {rate_hz: 10, z_m: 0.4}
# The robot section connects rover.truth to every sensor and rover.wheels to the odometry.
