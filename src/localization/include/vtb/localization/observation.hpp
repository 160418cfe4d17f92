#pragma once
// A local landmark map: what the on-board detectors saw at one instant, in the robot frame.
// Classes are resolved against the global map's class table (LandmarkMap::find_class); a class
// the map does not have is kUnknownClass and carries no information for the filter.

#include <cstdint>
#include <string>
#include <vector>

#include "vtb/localization/landmark_map.hpp"
#include "vtb/sensors/landmarks.hpp"

namespace vtb::localization {

inline constexpr ClassId kUnknownClass = 0xFFFF;

/// One landmark of a local landmark map as the filter uses it: its class resolved to the global
/// map's class table, its position and covariance in the robot frame. (What detectors publish is
/// vtb::LandmarkObservation, with class names, ranges and bearings; to_local_landmark() is the one
/// conversion, ObservationAdapter the component-level one.)
struct LocalLandmark {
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
  [[nodiscard]] static LocalLandmark at(ClassId class_id, double x_m, double y_m, double sigma_xy_m) {
    LocalLandmark o;
    o.class_id = class_id;
    o.x = x_m;
    o.y = y_m;
    o.cov_xx = o.cov_yy = sigma_xy_m * sigma_xy_m;
    o.cov_xy = 0.0;
    return o;
  }

  /// A range / bearing sighting: vtb::LandmarkObservation::from_range_bearing (the one range /
  /// bearing constructor) as a local landmark.
  [[nodiscard]] static LocalLandmark from_range_bearing(ClassId class_id, double range_m, double bearing_rad,
                                                        double sigma_range_m, double sigma_bearing_rad);
};

/// One local landmark map (all sightings of one instant, weighted jointly).
using LocalLandmarkMap = std::vector<LocalLandmark>;

/// A detector's observation as the filter's local landmark of class `class_id`: the position and
/// the (symmetrized) covariance scaled by `range_factor` (a range correction: position and
/// covariance scale together, the bearing is unchanged), the diameter as measured.
[[nodiscard]] inline LocalLandmark to_local_landmark(const LandmarkObservation& o, ClassId class_id,
                                                     double range_factor = 1.0) {
  LocalLandmark z;
  z.class_id = class_id;
  z.x = o.x_m * range_factor;
  z.y = o.y_m * range_factor;
  const double f2 = range_factor * range_factor;
  z.cov_xx = o.covariance[0] * f2;
  z.cov_xy = 0.5 * (o.covariance[1] + o.covariance[2]) * f2;
  z.cov_yy = o.covariance[3] * f2;
  z.diameter = o.diameter_m;
  return z;
}

inline LocalLandmark LocalLandmark::from_range_bearing(ClassId class_id, double range_m, double bearing_rad,
                                                       double sigma_range_m, double sigma_bearing_rad) {
  return to_local_landmark(
      LandmarkObservation::from_range_bearing(std::string(), range_m, bearing_rad, sigma_range_m, sigma_bearing_rad),
      class_id);
}

}  // namespace vtb::localization
