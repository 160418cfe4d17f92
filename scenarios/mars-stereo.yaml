# The Mars traverse of scenarios/mars-traverse.yaml seen by a mast-mounted navigation stereo pair
# (like a rover's Navcams: 640 x 480, 45 deg field of view, 0.3 m baseline, 1.8 m up, looking
# 0.3 rad down) instead of the lidar: image error models -> disparity -> stereo rock detector ->
# the Visual GPS against the orbital rock map, scored against the truth; and stereo visual
# odometry on the same pair, scored for drift. The lidar stays in the file, switched off.
#   vtb run scenarios/mars-stereo.yaml --duration 120
description: Mars stereo — the traverse with mast-mounted navigation stereo, stereo rock detector and the Visual GPS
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
  # One sun for the scenario: the cameras shade and cast shadows with it, the sun sensor sees it
  # (135 deg from north, 40 deg high, as mars-traverse.yaml's sun sensor).
  sun: {azimuth_rad: 2.356194490192345, elevation_rad: 0.6981317007977318}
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
  - name: navcam
    type: sim.stereo_camera
    # Regolith texture down to a few centimetres (wavelength 0.1 m, three octaves): stereo needs
    # something to match on the ground.
    params: {rate_hz: 1, width_px: 640, height_px: 480, hfov_rad: 0.785, baseline_m: 0.3, x_m: 0.5, z_m: 1.8,
             pitch_rad: 0.3, far_m: 200, haze_per_m: 0.004, texture_wavelength_m: 0.1}
  - name: lidar
    type: sim.laser_3d
    params: {enabled: false, rate_hz: 5, layers: 16, columns: 900, elevation_min_rad: -0.2618,
             elevation_max_rad: 0.2618, min_range_m: 0.5, max_range_m: 100, z_m: 1.6}
  - name: odometry
    type: sim.odometry
    params: {rate_hz: 20}
  - name: sun_sensor
    type: sim.sun_sensor
    params: {rate_hz: 1, z_m: 1.2}
  # Image errors on each camera: shot and read noise, a slight defocus, JPEG compression as a
  # rover's downlink would have it.
  - name: left_noise
    type: error.image_noise
    params: {full_well_electrons: 10000, read_sigma_electrons: 20}
  - name: right_noise
    type: error.image_noise
    params: {full_well_electrons: 10000, read_sigma_electrons: 20}
  - name: left_blur
    type: error.blur
    params: {defocus_radius_px: 0.5}
  - name: right_blur
    type: error.blur
    params: {defocus_radius_px: 0.5}
  - name: left_jpeg
    type: error.jpeg
    params: {quality: 90}
  - name: right_jpeg
    type: error.jpeg
    params: {quality: 90}
  - name: odometry_error
    type: error.odometry
    params: {scale_error: 0.02, heading_rate_bias_radps: 0.002}
  # Disparity of the pair, rectified from the images and the frame tree; f = 773 px and B = 0.3 m:
  # 128 disparities reach down to 1.8 m (the bottom row sees the ground at ~3 m).
  - name: disparity
    type: perception.stereo_disparity
    params: {num_disparities: 128}
  # Rocks within 10 m: a quarter pixel of disparity is 11 cm of range there (z² σ_d / (f B)).
  - name: rocks
    type: perception.stereo_rock_detector
    params: {max_range_m: 10}
  # Scored against the catalogue: a rock is in view when it is at least 0.5 m across (the map's
  # rocks), within 10 m and 50 pixels of the left camera's truth id image show it; also per range
  # band (0-4, 4-7, 7-10 m) in the report.
  - name: score_rocks
    type: experiment.detection_score
    params: {classes: rock, gate_m: 1.0, min_pixels: 50, min_diameter_m: 0.5, max_range_m: 10,
             range_bands_m: [4, 7]}
  # The Visual GPS as in mars-traverse.yaml. One 45 deg view within 10 m holds about one map rock
  # (0.02 per m² of 0.5 m and more), the lidar's 360 deg about twenty: see docs/camera.md for what
  # the filter makes of it.
  - name: visual_gps
    type: localization.visual_gps
    params: {init: pose, initial_pose: [-80, -40, 0], prior_sigma_xy_m: 2.0, prior_sigma_heading_rad: 0.1,
             global_particles: 20000, tracking_particles: 2000,
             candidate_search: true, candidate_submap_m: 15, candidate_query_pairs: 12,
             require_evidence: true, evidence_lost_after: 20}
  - name: metrics
    type: experiment.localization_metrics
  # Stereo visual odometry on the same (noisy, blurred, JPEG) pair, tracking from where the
  # (erroneous) wheel odometry puts the features, and its drift against the truth: the relative
  # half of the localization unit (issue #15; not yet fed to the filter).
  - name: vo
    type: perception.stereo_vo
  - name: vo_drift
    type: experiment.odometry_drift
connections:
  - navcam.left -> left_noise.in
  - navcam.right -> right_noise.in
  - left_noise.out -> left_blur.in
  - right_noise.out -> right_blur.in
  - left_blur.out -> left_jpeg.in
  - right_blur.out -> right_jpeg.in
  - left_jpeg.out -> disparity.left
  - right_jpeg.out -> disparity.right
  - disparity.disparity -> rocks.disparity
  - disparity.depth -> rocks.depth
  - disparity.valid -> rocks.valid
  - navcam.object_id -> rocks.object_id
  - rocks.landmarks -> score_rocks.detections
  - navcam.object_id -> score_rocks.object_id
  - rocks.landmarks -> visual_gps.landmarks
  - odometry.odometry -> odometry_error.in
  - odometry_error.out -> visual_gps.odometry
  - visual_gps.fix -> metrics.estimate
  - rover.truth -> metrics.truth
  - left_jpeg.out -> vo.left
  - right_jpeg.out -> vo.right
  - odometry_error.out -> vo.prior_odometry
  - vo.pose -> vo_drift.estimate
  - rover.truth -> vo_drift.truth
