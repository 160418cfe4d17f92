#pragma once
// GeoJSON landmark files (RFC 7946): a FeatureCollection of Point features, one per landmark —
// the world's truth catalogue (`vtb world export`) and landmark maps (`vtb map from-world`,
// `map: {file: X.geojson}`) share this one writer and reader.
//
//   {"type": "FeatureCollection", "vtb_coordinates": "...", "features": [
//     {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat, alt]},
//      "properties": {"id": 1, "class": "rock", "x_m": 3.5, "y_m": -2, "z_m": 0.1,
//                     "diameter": 0.8, "height": 0.3, "sigma_xy": 0}}, ...]}
//
// The coordinates are longitude and latitude in degrees and altitude in metres, as RFC 7946 asks
// (on the body the mapping describes: WGS84 for an Earth georeference, planetocentric elsewhere);
// the local map-frame position (x east, y north, z up, metres) is kept in x_m, y_m, z_m. The
// reader takes the position from x_m, y_m (z_m) — exactly what was written — and, in a file
// without them (written by hand or by an older vtb), from the coordinates read as local metres.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/core/geodetic.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb::world {

/// One Point feature.
struct GeoJsonLandmark {
  std::uint32_t id = 0;
  std::string landmark_class;        ///< "rock", "tree", ... (any name)
  Vec3 position_m = Vec3::Zero();    ///< local map frame (x east, y north, z up) [m]
  std::optional<double> diameter_m;  ///< nullopt = not in the file
  std::optional<double> height_m;
  std::optional<double> sigma_xy_m;
};

/// Longitude, latitude and altitude of a local map-frame position.
struct GeodeticMapping {
  std::function<GeodeticPosition(const Vec3& p_local_m)> to_geodetic;
  std::string description;  ///< what the coordinates are, for the file ("equirectangular about ...")
};
/// The mapping of a geodetic origin (see GeodeticOrigin).
[[nodiscard]] GeodeticMapping geodetic_mapping(const GeodeticOrigin& origin);

/// The GeoJSON text, one feature per line; numbers round-trip exactly.
[[nodiscard]] std::string landmarks_to_geojson(const std::vector<GeoJsonLandmark>& landmarks, const GeodeticMapping& mapping);
/// Parses the text; throws InputError naming `source_name`, the feature's index and what is wrong.
[[nodiscard]] std::vector<GeoJsonLandmark> landmarks_from_geojson(std::string_view text, const std::string& source_name);

}  // namespace vtb::world
