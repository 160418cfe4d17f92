# The Visual GPS on an imported UTIAS MRCLAM robot, landmark identities HIDDEN (all barcode tubes
# one class "tube", matched anonymously), from a global initialization (no start pose):
#
#   vtb import mrclam $VTB_DATA_DIR/mrclam/MRCLAM_Dataset6 --robot 1 -o robot1.mcap
#   vtb replay robot1.mcap --scenario scenarios/mrclam-anonymous.yaml --out out/mrclam-anon-r1 [--record out/r1-run.mcap]
#
# The recording's topics feed the filter (the producers `odometry` and `sightings` are not
# components here, so replay plays them); the map is the recording's attachment map.csv; the
# ground truth (truth.pose) stays in the recording for scoring. Sightings of the other robots
# (class "robot") are dropped. The map is nearly point-symmetric:
# ambiguity_check keeps scoring the mirrored pose. The filter settings are tools/mrclam.cpp's tuned_options()
# except the range model and the time diffusion (see below and docs/mrclam.md).
# `duration` is ignored on replay (the recording's length is used).
description: Visual GPS on an MRCLAM recording, landmark identities hidden (class-based matching)
seed: 1
duration: 1
map:
  attachment: map.csv
components:
  - name: vgps
    type: localization.visual_gps
    params:
      use_identity: false  # the observation class "tube" is the map's class
      ignore_classes: robot
      init: uniform
      area_margin_m: 1.5
      # sightings: the camera's apparent-size range is too long in the image centre (+3 %) and too
      # short towards the edges (-10 % at 0.55 rad): range_true = range / (1 + c0 + c2 b^2), a lens
      # calibration fitted on robot 1's sightings against its Vicon truth and checked on robots 2-5
      # (docs/mrclam.md). With it the range residuals shrink from 0.08-0.18 m to 0.02-0.05 m
      # (robust sd), so range sigma 0.06 m + 1 % of the range; bearing 0.008 rad; map sigma >= 2 cm
      range_correction_bearing: [0.026, -0.452]
      sigma_range_m: 0.06
      sigma_range_per_m: 0.01
      sigma_bearing_rad: 0.008
      map_sigma_min_m: 0.02
      # odometry: logged commands, followed ~0.25 s later; arcs in steps of <= 0.1 s
      odometry_delay_s: 0.25
      max_predict_step_s: 0.1
      global_particles: 30000
      tracking_particles: 3000
      clutter_probability: 0.1
      clutter_density_per_m2: 0.05
      gate_sigma: 4.0
      wide_weight: 0.2
      wide_inflation: 3.0
      forward_var_per_m: 0.002
      forward_var_per_rad: 0.0002
      lateral_var_per_m: 0.0002
      heading_var_per_rad: 0.03
      heading_var_per_m: 0.004
      # time diffusion (1 cm/sqrt(s), 3 mrad/sqrt(s)): with the sharper range model a cloud that
      # converged a little off must still be able to move while the robot stands still
      xy_var_per_s: 1.0e-4
      heading_var_per_s: 1.0e-5
      threshold_end: 12.0
      min_global_iterations: 10
      convergence_spread_xy_m: 0.2
      # global search on a tempered likelihood (covariances x 10, i.e. about the old 0.2 m sighting
      # sigma): with the sharp sighting model the search otherwise eliminates the true mode early
      # (hidden: locks onto the mirror image; known: robot 4 converged 1 m off)
      global_search_covariance_scale: 10.0
      ambiguity_check: true
      ambiguity_switch_margin: 8.0
      # each self-similar alternative a tracked cloud of 3000 particles, not the fixed grid, which
      # is too coarse for the sharp sighting model (300, as mrclam_eval has, often missed the peak
      # of the true pose when the filter had converged on the mirror image: robot 1, seed 2 stayed
      # on the mirror until 188 s)
      ambiguity_shadow_particles: 3000
      # the fix only when the evidence says converged: consistent sightings and the estimate ahead
      # of every tracked alternative by 10 nats (while the mirror is not ruled out: ambiguous)
      require_evidence: true
  # Scores the fixes against the recording's Vicon truth (interpolated to the fix times) into
  # summary.json's metrics, report.html and metrics.csv.
  - name: metrics
    type: experiment.localization_metrics
connections:
  - odometry.odom -> vgps.odometry
  - sightings.landmarks -> vgps.landmarks
  - vgps.fix -> metrics.estimate
  - truth.pose -> metrics.truth
