#pragma once
// A local landmark map: what the on-board detectors saw at one instant, in the robot frame.
// Classes are resolved against the global map's class table (LandmarkMap::find_class); a class
// the map does not have is kUnknownClass and carries no information for the filter.

#include <cmath>
#include <cstdint>
#include <vector>

#include "vtb/localization/landmark_map.hpp"

namespace vtb::localization {

inline constexpr ClassId kUnknownClass = 0xFFFF;

struct LandmarkObservation {
  ClassId class_id = kUnknownClass;
  double x = 0.0;  ///< robot frame, forward [m]
  double y = 0.0;  ///< robot frame, left [m]
  /// Position covariance in the robot frame [m^2] (symmetric positive definite).
  double cov_xx = 0.01;
  double cov_xy = 0.0;
  double cov_yy = 0.01;
  double diameter = 0.0;        ///< measured size [m], 0 = not measured
  double height = 0.0;          ///< measured height [m], 0 = not measured
  double sigma_diameter = 0.1;  ///< 1-sigma of the measured diameter [m]
  double sigma_height = 0.1;    ///< 1-sigma of the measured height [m]

  /// A point at (x, y) in the robot frame with isotropic 1-sigma `sigma_xy_m`.
  [[nodiscard]] static LandmarkObservation at(ClassId class_id, double x_m, double y_m, double sigma_xy_m) {
    LandmarkObservation o;
    o.class_id = class_id;
    o.x = x_m;
    o.y = y_m;
    o.cov_xx = o.cov_yy = sigma_xy_m * sigma_xy_m;
    o.cov_xy = 0.0;
    return o;
  }

  /// A range / bearing sighting (bearing counter-clockwise from the robot's forward axis), its
  /// polar noise propagated to a Cartesian covariance (first order).
  [[nodiscard]] static LandmarkObservation from_range_bearing(ClassId class_id, double range_m, double bearing_rad,
                                                              double sigma_range_m, double sigma_bearing_rad) {
    LandmarkObservation o;
    o.class_id = class_id;
    const double c = std::cos(bearing_rad);
    const double s = std::sin(bearing_rad);
    o.x = range_m * c;
    o.y = range_m * s;
    const double vr = sigma_range_m * sigma_range_m;
    const double vt = range_m * range_m * sigma_bearing_rad * sigma_bearing_rad;  // tangential
    o.cov_xx = c * c * vr + s * s * vt;
    o.cov_yy = s * s * vr + c * c * vt;
    o.cov_xy = c * s * (vr - vt);
    return o;
  }
};

/// One local landmark map (all sightings of one instant, weighted jointly).
using LocalLandmarkMap = std::vector<LandmarkObservation>;

}  // namespace vtb::localization
