# A harvester-like vehicle driving the strip roads of a managed forest stand (200 m x 200 m, trees
# at about 2.5 m spacing) with front and rear 2D laser scanners, GPS, compass and wheel odometry —
# and the whole Visual GPS chain: sensors -> error models -> tree detectors -> particle filter
# against an aerial tree map (position error 0.5 m) -> metrics against the ground truth.
#   vtb run scenarios/forest.yaml --duration 60
description: Forest stand — harvester on strip roads with two 2D lasers, GPS and compass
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
  - name: laser_front
    type: sim.laser_2d
    params: {rate_hz: 10, beams: 1081, fov_rad: 4.71238898, min_range_m: 0.2, max_range_m: 40,
             x_m: 2.4, z_m: 1.5}
  - name: laser_rear
    type: sim.laser_2d
    params: {rate_hz: 10, beams: 1081, fov_rad: 4.71238898, min_range_m: 0.2, max_range_m: 40,
             x_m: -2.4, z_m: 1.5, yaw_rad: 3.14159265}
  - name: gps
    type: sim.gps
    params: {rate_hz: 5, z_m: 3.5}
  - name: compass
    type: sim.compass
    params: {rate_hz: 10, z_m: 3.0}
  - name: odometry
    type: sim.odometry
    params: {rate_hz: 20}
  # Error models: the lasers' range noise, odometry scale / heading-rate errors, GPS under the
  # canopy (metres of error, drift, multipath), a compass disturbed by the machine's steel.
  - name: laser_front_noise
    type: error.range_noise
    params: {sigma_m: 0.01, sigma_per_m: 0.0005}
  - name: laser_rear_noise
    type: error.range_noise
    params: {sigma_m: 0.01, sigma_per_m: 0.0005}
  - name: odometry_error
    type: error.odometry
    params: {scale_error: 0.03, heading_rate_bias_radps: 0.003}
  - name: gps_error
    type: error.gps
    params: {sigma_horizontal_m: 2.0, drift_sigma_m: 3.0, drift_tau_s: 120, multipath_rate_hz: 0.01}
  - name: compass_error
    type: error.compass
    params: {sigma_rad: 0.02, bias_rad: 0.03}
  # Tree detectors on both (realistic) scans, one local landmark map per instant. Each looks its
  # laser's mount up in the frame tree by the scan's frame (laser_front, laser_rear).
  - name: trees_front
    type: perception.laser_tree_detector
  - name: trees_rear
    type: perception.laser_tree_detector
  - name: trees
    type: perception.merge_landmarks
  # Each detector scored against the truth catalogue: a trunk counts as in view when at least 4
  # beams of the ideal scan hit it; the detections lie at the height of the scan's laser.
  - name: score_trees_front
    type: experiment.detection_score
    params: {classes: tree, gate_m: 1.0, min_beams: 4, detection_height: scan}
  - name: score_trees_rear
    type: experiment.detection_score
    params: {classes: tree, gate_m: 1.0, min_beams: 4, detection_height: scan}
  # The Visual GPS: global initialization over the whole stand (position unknown; heading within
  # 3 sigma of the compass), then tracking on every local tree map.
  - name: visual_gps
    type: localization.visual_gps
    # Candidates from pairs of trees find the stand at any size; the fix is given only when the
    # evidence says converged, and a pose that stops fitting for 20 local maps is searched again.
    params: {init: compass, prior_sigma_heading_rad: 0.1, global_particles: 200000, tracking_particles: 2000,
             min_global_iterations: 10, candidate_search: true, require_evidence: true, evidence_lost_after: 20}
  - name: metrics
    type: experiment.localization_metrics
connections:
  - laser_front.scan -> laser_front_noise.in
  - laser_rear.scan -> laser_rear_noise.in
  - odometry.odometry -> odometry_error.in
  - gps.fix -> gps_error.in
  - compass.heading -> compass_error.in
  - laser_front_noise.out -> trees_front.scan
  - laser_rear_noise.out -> trees_rear.scan
  - trees_front.landmarks -> trees.a
  - trees_rear.landmarks -> trees.b
  - trees_front.landmarks -> score_trees_front.detections
  - laser_front.scan -> score_trees_front.scan
  - trees_rear.landmarks -> score_trees_rear.detections
  - laser_rear.scan -> score_trees_rear.scan
  - trees.landmarks -> visual_gps.landmarks
  - odometry_error.out -> visual_gps.odometry
  - gps_error.out -> visual_gps.gps
  - compass_error.out -> visual_gps.compass
  - visual_gps.fix -> metrics.estimate
  - harvester.truth -> metrics.truth
