# The forest stand of scenarios/forest.yaml with a stereo camera instead of the lasers (issue #14,
# work in progress): a forward-looking stereo pair -> image error models -> disparity ->
# stereo tree detector -> the Visual GPS against the aerial tree map, scored against the truth.
#   vtb run scenarios/forest-stereo.yaml --duration 60
description: Forest stand — harvester on strip roads with a stereo camera, GPS and compass
seed: 7
duration: 600
world:
  generator: forest
  forest:
    size_x_m: 200
    size_y_m: 200
    resolution_m: 0.25
    mean_spacing_m: 2.5
    dbh_min_m: 0.15
    dbh_max_m: 0.5
    clutter_density_per_m2: 0.02
  # Strip roads (4.5 m wide) along the vehicle's path: no trees, stumps or bushes on them.
  clearings:
    - {from: [-80, -60], to: [80, -60], width_m: 4.5}
    - {from: [80, -60], to: [80, -40], width_m: 4.5}
    - {from: [80, -40], to: [-80, -40], width_m: 4.5}
    - {from: [-80, -40], to: [-80, -20], width_m: 4.5}
    - {from: [-80, -20], to: [80, -20], width_m: 4.5}
    - {from: [80, -20], to: [80, 0], width_m: 4.5}
    - {from: [80, 0], to: [-80, 0], width_m: 4.5}
# The aerial tree map (remote sensing): every tree of the stand, 0.5 m position error, 5 % missed,
# 2 % false trees, 15 % size error. `vtb map from-world scenarios/forest.yaml -o map.csv` writes it.
map:
  from_world: {classes: [tree], sigma_m: 0.5, omission_rate: 0.05, commission_rate: 0.02, size_error: 0.15}
robot:
  name: harvester
  rate_hz: 50
  speed_mps: 1.0
  track_width_m: 2.6
  wheelbase_m: 4.0
  control: {lookahead_m: 4.0, max_yaw_rate_radps: 0.3, goal_tolerance_m: 1.0}
  slip: {soil_friction: 0.7, shear_slip: 0.06, rolling_resistance: 0.08, yaw_slip: 0.1, lateral_gain: 0.1}
  path:
    waypoints:
      - [-80, -60]
      - [80, -60]
      - [80, -40]
      - [-80, -40]
      - [-80, -20]
      - [80, -20]
      - [80, 0]
      - [-80, 0]
components:
  # A forward stereo pair on the cab roof, looking slightly down; 2 pairs per second.
  - name: stereo_cam
    type: sim.stereo_camera
    # Bark and ground texture down to 2.5 cm (wavelength 0.2 m, three octaves), so that trunks a few
    # metres away still have texture to match.
    params: {rate_hz: 2, width_px: 640, height_px: 480, hfov_rad: 1.2, baseline_m: 0.3, x_m: 1.0, z_m: 2.5,
             pitch_rad: 0.12, far_m: 60, texture_wavelength_m: 0.2}
  - name: gps
    type: sim.gps
    params: {rate_hz: 5, z_m: 3.5}
  - name: compass
    type: sim.compass
    params: {rate_hz: 10, z_m: 3.0}
  - name: odometry
    type: sim.odometry
    params: {rate_hz: 20}
  # Image errors per camera (shot and read noise), odometry, GPS and compass errors as in forest.yaml.
  - name: left_noise
    type: error.image_noise
    params: {full_well_electrons: 10000, read_sigma_electrons: 20}
  - name: right_noise
    type: error.image_noise
    params: {full_well_electrons: 10000, read_sigma_electrons: 20}
  - name: odometry_error
    type: error.odometry
    params: {scale_error: 0.03, heading_rate_bias_radps: 0.003}
  - name: gps_error
    type: error.gps
    params: {sigma_horizontal_m: 2.0, drift_sigma_m: 3.0, drift_tau_s: 120, multipath_rate_hz: 0.01}
  - name: compass_error
    type: error.compass
    params: {sigma_rad: 0.02, bias_rad: 0.03}
  # Disparity of the (noisy) pair, rectified from the images and the frame tree; 128 disparities
  # reach down to 2.2 m (f = 467 px, B = 0.3 m).
  - name: disparity
    type: perception.stereo_disparity
    params: {num_disparities: 128}
  # Trunks within 15 m: beyond, a 0.3 m baseline gives range errors of more than 0.4 m
  # (σ_range = z² σ_d / (f B)) and far ground reads as standing regions.
  - name: trees
    type: perception.stereo_tree_detector
    params: {max_range_m: 15}
  # Scored against the catalogue: a trunk is in view when 50 pixels of the left camera's truth id
  # image show it, within 15 m.
  - name: score_trees
    type: experiment.detection_score
    params: {classes: tree, gate_m: 1.0, min_pixels: 50, max_range_m: 15}
  - name: visual_gps
    type: localization.visual_gps
    params: {init: compass, prior_sigma_heading_rad: 0.1, global_particles: 200000, tracking_particles: 2000,
             min_global_iterations: 10, candidate_search: true, require_evidence: true, evidence_lost_after: 20}
  - name: metrics
    type: experiment.localization_metrics
connections:
  - stereo_cam.left -> left_noise.in
  - stereo_cam.right -> right_noise.in
  - left_noise.out -> disparity.left
  - right_noise.out -> disparity.right
  - disparity.disparity -> trees.disparity
  - disparity.depth -> trees.depth
  - disparity.valid -> trees.valid
  - stereo_cam.object_id -> trees.object_id
  - odometry.odometry -> odometry_error.in
  - gps.fix -> gps_error.in
  - compass.heading -> compass_error.in
  - trees.landmarks -> score_trees.detections
  - stereo_cam.object_id -> score_trees.object_id
  - trees.landmarks -> visual_gps.landmarks
  - odometry_error.out -> visual_gps.odometry
  - gps_error.out -> visual_gps.gps
  - compass_error.out -> visual_gps.compass
  - visual_gps.fix -> metrics.estimate
  - harvester.truth -> metrics.truth
