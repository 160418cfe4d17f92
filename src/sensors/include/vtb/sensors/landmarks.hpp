#pragma once
// The local landmark map: landmarks seen by the rover in one instant, in base_link. Tree and
// rock detectors publish it; dataset importers (MRCLAM sightings, Victoria Park tree detections)
// publish the same type, so the Visual GPS filter runs unchanged on simulated and real data.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vtb/board/payload.hpp"

namespace vtb {

struct LandmarkObservation {
  std::string landmark_class;        ///< "tree", "rock", "landmark", ... (matched against the map's classes)
  double x_m = 0.0;                  ///< position in base_link (x forward, y left)
  double y_m = 0.0;
  double range_m = 0.0;              ///< the same position as range and bearing
  double bearing_rad = 0.0;
  double diameter_m = 0.0;           ///< estimated size; 0 = unknown
  std::array<double, 4> covariance{};  ///< 2x2 row-major over x, y in base_link (m²)
  std::int64_t identity = -1;        ///< known identity (e.g. a barcode's subject number), -1 = anonymous
  std::uint32_t truth_id = 0;        ///< the simulation's catalogue id of what was seen (scoring only); 0 = unknown

  /// A range / bearing sighting (bearing counter-clockwise from the robot's forward axis): x, y and
  /// the polar noise propagated to a Cartesian covariance (first order),
  ///   cov = J diag(sigma_range^2, sigma_bearing^2) J^T,  J = d(x, y) / d(range, bearing).
  /// The one range / bearing constructor: importers use it, and so does the Visual GPS when it
  /// replaces an observation's covariance by its own range / bearing model.
  [[nodiscard]] static LandmarkObservation from_range_bearing(std::string landmark_class, double range_m,
                                                              double bearing_rad, double sigma_range_m,
                                                              double sigma_bearing_rad);

  friend bool operator==(const LandmarkObservation&, const LandmarkObservation&) = default;
};

struct LandmarkObservations {
  std::vector<LandmarkObservation> landmarks;
  friend bool operator==(const LandmarkObservations&, const LandmarkObservations&) = default;
};

template <>
struct PayloadTraits<LandmarkObservations> {
  static constexpr std::string_view name = "vtb.LandmarkObservations";
  static nlohmann::json to_json(const LandmarkObservations& v);
  static LandmarkObservations from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

}  // namespace vtb
