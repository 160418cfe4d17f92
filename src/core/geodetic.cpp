#include "vtb/core/geodetic.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "vtb/core/error.hpp"

namespace vtb {

void GeodeticOrigin::validate() const {
  if (!(latitude_deg > -90.0 && latitude_deg < 90.0)) {
    throw InputError(fmt::format("geodetic origin latitude_deg {} must lie in (-90, 90)", latitude_deg));
  }
  if (!(longitude_deg >= -180.0 && longitude_deg <= 180.0)) {
    throw InputError(fmt::format("geodetic origin longitude_deg {} must lie in [-180, 180]", longitude_deg));
  }
  if (!(radius_m > 0.0) || !std::isfinite(radius_m)) {
    throw InputError(fmt::format("geodetic origin radius_m {} must be > 0", radius_m), std::nullopt,
                     "Mars: 3389500, Earth: 6371000");
  }
  if (!std::isfinite(altitude_m)) throw InputError("geodetic origin altitude_m must be finite");
}

GeodeticPosition to_geodetic(const GeodeticOrigin& origin, const std::array<double, 3>& p_map_m) {
  constexpr double kDegPerRad = 180.0 / std::numbers::pi;
  const double cos_lat = std::cos(origin.latitude_deg / kDegPerRad);
  GeodeticPosition g;
  g.latitude_deg = origin.latitude_deg + p_map_m[1] / origin.radius_m * kDegPerRad;
  const double longitude = origin.longitude_deg + p_map_m[0] / (origin.radius_m * cos_lat) * kDegPerRad;
  g.longitude_deg = longitude - 360.0 * std::floor((longitude + 180.0) / 360.0);
  g.altitude_m = origin.altitude_m + p_map_m[2];
  return g;
}

}  // namespace vtb
