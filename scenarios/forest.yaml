# A harvester-like vehicle driving the strip roads of a managed forest stand (200 m x 200 m, trees
# at about 2.5 m spacing) with front and rear 2D laser scanners, GPS, compass and wheel odometry.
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
  # Tree detectors on both lasers (mount parameters = the laser's mounting), each scored against
  # the truth catalogue: a trunk counts as in view when at least 3 beams of the ideal scan hit it.
  - name: trees_front
    type: perception.laser_tree_detector
    params: {x_m: 2.4, z_m: 1.5}
  - name: trees_rear
    type: perception.laser_tree_detector
    params: {x_m: -2.4, z_m: 1.5, yaw_rad: 3.14159265}
  - name: score_trees_front
    type: perception.detection_score
    params: {classes: tree, gate_m: 1.0, min_beams: 4, detection_height_m: 1.5}
  - name: score_trees_rear
    type: perception.detection_score
    params: {classes: tree, gate_m: 1.0, min_beams: 4, detection_height_m: 1.5}
connections:
  - laser_front.scan -> trees_front.scan
  - laser_rear.scan -> trees_rear.scan
  - trees_front.landmarks -> score_trees_front.detections
  - laser_front.scan -> score_trees_front.scan
  - trees_rear.landmarks -> score_trees_rear.detections
  - laser_rear.scan -> score_trees_rear.scan
