#pragma once
// Geodetic positions of the local map frame (x east, y north, z up): an origin on the planet and
// the mapping of map positions to latitude, longitude and altitude about it.

#include <array>

namespace vtb {

/// Where the map frame's origin lies on the planet (the recording's foxglove.LocationFix views,
/// GeoJSON landmark files). The mapping is
/// equirectangular about the origin on a sphere of radius `radius_m` (planetocentric latitude):
///   latitude  = latitude_deg  + deg(y / radius_m)
///   longitude = longitude_deg + deg(x / (radius_m cos(latitude_deg)))
///   altitude  = altitude_m + z
/// which is exact to well under a metre within tens of kilometres of the origin (a traverse),
/// and is only a display aid: vtb itself works in the map frame.
struct GeodeticOrigin {
  double latitude_deg = 18.4447;    ///< default: Jezero crater, Mars (planetocentric, deg north)
  double longitude_deg = 77.4508;   ///< default: Jezero crater, Mars (deg east)
  double altitude_m = 0.0;          ///< altitude of the map origin [m]
  double radius_m = 3'389'500.0;    ///< sphere radius [m]; default Mars' mean radius (Earth: 6371000)
  /// Throws vtb::InputError: latitude in (-90, 90), longitude in [-180, 180], radius > 0.
  void validate() const;
};

struct GeodeticPosition {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;  ///< wrapped to [-180, 180)
  double altitude_m = 0.0;
};

/// The geodetic position of map-frame position `p_map_m` (x east, y north, z up).
[[nodiscard]] GeodeticPosition to_geodetic(const GeodeticOrigin& origin, const std::array<double, 3>& p_map_m);

}  // namespace vtb
