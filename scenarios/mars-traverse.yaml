# The default scenario: a rover traverse over procedural Mars terrain; the 2D laser, lidar, odometry
# and IMU pass through error models (`vtb run --ideal` switches them all off); rocks detected in the
# lidar scans are matched by the Visual GPS against an orbital rock map (rocks of 0.5 m and more,
# 0.5 m position error), starting from the traverse's last known pose (2 m, 0.1 rad).
# 256 m x 256 m at 0.25 m (craters, Golombek-Rapp rocks), a 360 m lawnmower traverse at 0.5 m/s,
# 2D and 3D laser, wheel odometry, IMU, sun sensor and inclinometer.
#   vtb run scenarios/mars-traverse.yaml                  # the whole traverse (~12 min of sim time)
#   vtb run scenarios/mars-traverse.yaml --duration 30    # a shorter piece
#   vtb world export scenarios/mars-traverse.yaml -o landmarks.geojson
#   vtb plot-scan out/demo -o scan.png --time 60               # ideal vs realistic 2D scan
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
# The orbital map: rocks at least 0.5 m across (HiRISE resolves them), 0.5 m position error,
# 10 % missed, 2 % false, 15 % size error.
map:
  from_world: {classes: [rock], sigma_m: 0.5, min_size_m_per_class: {rock: 0.5}, omission_rate: 0.1,
               commission_rate: 0.02, size_error: 0.15}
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
  # Error models (step 2 of the method): ideal -> realistic, each switchable with `enabled`.
  - name: laser_reflect
    type: error.reflectivity          # dark rocks and grazing angles return less and noisier
    params: {rho_min: 0.01, rho_full: 0.08, sigma0_m: 0.005}
  - name: laser_noise
    type: error.range_noise
    params: {sigma_m: 0.01, sigma_per_m: 0.001, resolution_m: 0.001}
  - name: laser_dropout
    type: error.beam_dropout
    params: {probability: 0.01}
  - name: laser_limits
    type: error.range_limits
    params: {min_range_m: 0.1, max_range_m: 30, max_incidence_rad: 1.45}
  - name: odometry_error
    type: error.odometry
    params: {scale_error: 0.02, heading_rate_bias_radps: 0.002}
  - name: imu_error
    type: error.imu
    params: {gyro_noise_density_radps_per_sqrt_hz: 0.0003, accel_noise_density_mps2_per_sqrt_hz: 0.002}
  - name: sun_sensor
    type: sim.sun_sensor
    params: {rate_hz: 1, z_m: 1.2, sun_azimuth_rad: 2.35619449, sun_elevation_rad: 0.6981317}
  - name: inclinometer
    type: sim.inclinometer
    params: {rate_hz: 10, z_m: 0.4}
  # Rock detector on the 3D lidar (its mount comes from the frame tree, by the scan's frame),
  # scored against the truth catalogue: a rock counts as in view when it is at least 0.5 m across
  # (the map's rocks, which the detector is set up for), within 20 m and hit by 4 ideal beams at
  # least 0.2 m above its base (its height threshold; hits at its foot cannot be told from the
  # ground).
  - name: lidar_noise
    type: error.range_noise
    params: {sigma_m: 0.02, sigma_per_m: 0.0005}
  # Rocks at least 0.2 m high: the orbital map holds rocks of 0.5 m and more, and this world's rocks
  # stand half as high as they are wide (mars.rocks.height_ratio 0.5), so a 0.5 m rock is 0.25 m
  # high; 0.2 m leaves room for the detector's height error. Lower, most detections are rocks too
  # small for the map (at 0.1 m 16 % of the detections are map rocks, at 0.2 m 53 %; seed 3).
  - name: rocks_lidar
    type: perception.laser_rock_detector
    params: {max_range_m: 20, min_height_m: 0.2}
  - name: score_rocks_lidar
    type: experiment.detection_score
    params: {classes: rock, gate_m: 1.0, min_beams: 4, min_diameter_m: 0.5, max_range_m: 20,
             min_hit_height_m: 0.2}
  # The Visual GPS on the detected rocks; odometry carries the pose between them. The candidate
  # search looks at the rocks of the last 15 m of driving (one scan holds 2-6 map rocks among
  # 5-15 detections: too few to single out a place in the map); the fix is given only when the
  # evidence says converged (sightings consistent, the estimate 10 nats ahead of the best other
  # place the search finds on those 15 m), and a search starts again over the reachable area
  # after 20 local maps that do not fit. Without a start pose (no GPS, no compass):
  #   vtb run scenarios/mars-traverse.yaml --duration 60 --set visual_gps.init=uniform
  # (sweeps/global-init-mars.yaml runs it on 20 seeds; docs/visual-gps.md has the figures).
  - name: visual_gps
    type: localization.visual_gps
    params: {init: pose, initial_pose: [-80, -40, 0], prior_sigma_xy_m: 2.0, prior_sigma_heading_rad: 0.1,
             global_particles: 20000, tracking_particles: 2000,
             candidate_search: true, candidate_submap_m: 15, candidate_query_pairs: 12,
             require_evidence: true, evidence_lost_after: 20}
  - name: metrics
    type: experiment.localization_metrics
connections:
  - lidar.scan -> lidar_noise.in
  - lidar_noise.out -> rocks_lidar.scan
  - rocks_lidar.landmarks -> visual_gps.landmarks
  - odometry_error.out -> visual_gps.odometry
  - visual_gps.fix -> metrics.estimate
  - rover.truth -> metrics.truth
  - rocks_lidar.landmarks -> score_rocks_lidar.detections
  - lidar.scan -> score_rocks_lidar.scan
  - laser_front.scan -> laser_reflect.in
  - laser_reflect.out -> laser_noise.in
  - laser_noise.out -> laser_dropout.in
  - laser_dropout.out -> laser_limits.in
  - odometry.odometry -> odometry_error.in
  - imu.imu -> imu_error.in
# Ideal and realistic 2D scans (and truth) are recorded at 2 Hz for `vtb plot-scan` and Foxglove.
record:
  file: recording.mcap
  topics: [laser_front.scan, laser_limits.out, rover.truth, odometry.odometry, odometry_error.out]
  max_rate_hz: 2
# The robot section connects rover.truth to every sensor and rover.wheels to the odometry.
