# Two 2D lasers on a small Mars patch, each with its own chain of error models, the front scan
# also feeding a rock detector; everything is recorded. `vtb plot-scan` must follow the error
# chain of the first laser (front: ideal scan -> noise -> limits) and name the other laser.
seed: 3
duration: 2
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
  - name: laser_front
    type: sim.laser_2d
    params: {rate_hz: 5, beams: 181, fov_rad: 3.14159265, max_range_m: 20, x_m: 0.7, z_m: 0.6, pitch_rad: 0.08}
  - name: laser_rear
    type: sim.laser_2d
    params: {rate_hz: 5, beams: 181, fov_rad: 3.14159265, max_range_m: 20, x_m: -0.7, z_m: 0.6, pitch_rad: 0.2, yaw_rad: 3.14159265}
  - name: front_noise
    type: error.range_noise
    params: {sigma_m: 0.05}
  - name: front_limits
    type: error.range_limits
    params: {max_range_m: 12}
  - name: rear_noise
    type: error.range_noise
    params: {sigma_m: 0.05}
  - name: rocks_front
    type: perception.laser_rock_detector
    params: {max_range_m: 20}
connections:
  - laser_front.scan -> front_noise.in
  - front_noise.out -> front_limits.in
  - laser_rear.scan -> rear_noise.in
  - laser_front.scan -> rocks_front.scan
record:
  file: recording.mcap
