#pragma once
// The particle filter's odometry noise model: for an increment that drives `distance_m` and
// turns `turn_rad` in `dt_s`, independent forward, lateral and heading errors with
//
//   var_forward = forward_var_per_m * distance + forward_var_per_rad * turn + xy_var_per_s * dt
//   var_lateral = lateral_var_per_m * distance + xy_var_per_s * dt
//   var_heading = heading_var_per_rad * turn + heading_var_per_m * distance + heading_var_per_s * dt
//
// The variances grow with the motion, so they do not depend on how finely the motion is cut into
// steps; the time terms are a small floor for a robot standing still.

namespace vtb::localization {

struct MotionNoise {
  double forward_var_per_m = 0.002;        ///< forward variance per metre travelled [m^2/m], >= 0
  double forward_var_per_rad = 0.0002;     ///< forward variance per radian turned [m^2/rad], >= 0
  double lateral_var_per_m = 0.0005;       ///< lateral variance per metre travelled [m^2/m], >= 0
  double heading_var_per_rad = 0.002;      ///< heading variance per radian turned [rad^2/rad], >= 0
  double heading_var_per_m = 0.002;        ///< heading variance per metre travelled [rad^2/m], >= 0
  double xy_var_per_s = 1e-5;              ///< position diffusion even when still [m^2/s], >= 0
  double heading_var_per_s = 1e-6;         ///< heading diffusion even when still [rad^2/s], >= 0

  struct Variances {
    double forward_m2, lateral_m2, heading_rad2;
  };
  /// The variances of one increment; distance_m, turn_rad >= 0.
  [[nodiscard]] Variances variances(double distance_m, double turn_rad, double dt_s) const {
    return {forward_var_per_m * distance_m + forward_var_per_rad * turn_rad + xy_var_per_s * dt_s,
            lateral_var_per_m * distance_m + xy_var_per_s * dt_s,
            heading_var_per_rad * turn_rad + heading_var_per_m * distance_m + heading_var_per_s * dt_s};
  }

  /// Throws InputError naming the first bad field ("motion.<field>").
  void validate() const;
};

}  // namespace vtb::localization
