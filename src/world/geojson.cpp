#include "vtb/world/geojson.hpp"

#include <fmt/format.h>

#include <charconv>
#include <limits>
#include <nlohmann/json.hpp>

#include "vtb/core/error.hpp"

namespace vtb::world {

namespace {

/// Shortest text that reads back as the same double.
std::string number(double v) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), v);
  return std::string(buffer.data(), result.ptr);
}

std::string optional_number(const std::optional<double>& v) { return v ? number(*v) : std::string("null"); }

/// One feature's landmark; `fail` makes the located error.
template <class Fail>
GeoJsonLandmark parse_feature(const nlohmann::json& f, Fail fail) {
  if (!f.is_object() || f.value("type", std::string()) != "Feature") throw fail("not a GeoJSON Feature");
  if (!f.contains("geometry") || !f["geometry"].is_object()) throw fail("no geometry");
  const auto& g = f["geometry"];
  if (g.value("type", std::string()) != "Point") throw fail("geometry is not a Point");
  if (!g.contains("coordinates") || !g["coordinates"].is_array()) throw fail("the Point has no coordinates");
  const auto& c = g["coordinates"];
  if (c.size() != 2 && c.size() != 3) throw fail("coordinates must be [longitude, latitude] or [longitude, latitude, altitude]");
  for (const auto& v : c) {
    if (!v.is_number()) throw fail("coordinates must be numbers");
  }
  if (!f.contains("properties") || !f["properties"].is_object()) throw fail("no properties object");
  const auto& p = f["properties"];
  auto number_property = [&](const char* key) -> std::optional<double> {
    if (!p.contains(key) || p[key].is_null()) return std::nullopt;
    if (!p[key].is_number()) throw fail(fmt::format("property '{}' is not a number", key));
    return p[key].get<double>();
  };
  if (!p.contains("id")) throw fail("property 'id' is missing");
  if (!p["id"].is_number_unsigned() && !(p["id"].is_number_integer() && p["id"].get<std::int64_t>() >= 0))
    throw fail("property 'id' is not a non-negative integer");
  const auto id64 = p["id"].get<std::uint64_t>();
  if (id64 > std::numeric_limits<std::uint32_t>::max()) throw fail("property 'id' does not fit 32 bits");
  if (!p.contains("class") || !p["class"].is_string()) throw fail("property 'class' is missing or not a string");
  GeoJsonLandmark l;
  l.id = static_cast<std::uint32_t>(id64);
  l.landmark_class = p["class"].get<std::string>();
  const auto x = number_property("x_m");
  const auto y = number_property("y_m");
  if (x.has_value() != y.has_value()) throw fail("properties 'x_m' and 'y_m' go together");
  if (x) {
    l.position_m = Vec3(*x, *y, number_property("z_m").value_or(0.0));
  } else {  // no local position: the coordinates are local metres
    l.position_m = Vec3(c[0].get<double>(), c[1].get<double>(), c.size() == 3 ? c[2].get<double>() : 0.0);
  }
  l.diameter_m = number_property("diameter");
  l.height_m = number_property("height");
  l.sigma_xy_m = number_property("sigma_xy");
  return l;
}

}  // namespace

GeodeticMapping geodetic_mapping(const GeodeticOrigin& origin) {
  origin.validate();
  return GeodeticMapping{
      [origin](const Vec3& p) { return to_geodetic(origin, {p.x(), p.y(), p.z()}); },
      fmt::format("equirectangular about latitude {} deg, longitude {} deg, altitude {} m on a sphere of radius {} m",
                  origin.latitude_deg, origin.longitude_deg, origin.altitude_m, origin.radius_m)};
}

std::string landmarks_to_geojson(const std::vector<GeoJsonLandmark>& landmarks, const GeodeticMapping& mapping) {
  const std::string about = fmt::format(
      "coordinates: longitude, latitude [deg], altitude [m] ({}); properties x_m, y_m, z_m: the local map frame "
      "(x east, y north, z up) [m]",
      mapping.description);
  std::string out = "{\"type\": \"FeatureCollection\", \"vtb_coordinates\": " + nlohmann::json(about).dump() +
                    ", \"features\": [";
  for (std::size_t i = 0; i < landmarks.size(); ++i) {
    const GeoJsonLandmark& l = landmarks[i];
    const GeodeticPosition g = mapping.to_geodetic(l.position_m);
    out += fmt::format(
        "{}\n  {{\"type\": \"Feature\", \"geometry\": {{\"type\": \"Point\", \"coordinates\": [{}, {}, {}]}}, "
        "\"properties\": {{\"id\": {}, \"class\": {}, \"x_m\": {}, \"y_m\": {}, \"z_m\": {}, \"diameter\": {}, "
        "\"height\": {}, \"sigma_xy\": {}}}}}",
        i == 0 ? "" : ",", number(g.longitude_deg), number(g.latitude_deg), number(g.altitude_m), l.id,
        nlohmann::json(l.landmark_class).dump(), number(l.position_m.x()), number(l.position_m.y()),
        number(l.position_m.z()), optional_number(l.diameter_m), optional_number(l.height_m),
        optional_number(l.sigma_xy_m));
  }
  out += "\n]}\n";
  return out;
}

std::vector<GeoJsonLandmark> landmarks_from_geojson(std::string_view text, const std::string& source_name) {
  nlohmann::json doc;
  const SourceLocation file{source_name};
  try {
    doc = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(fmt::format("not valid JSON: {}", e.what()), file);
  }
  if (!doc.is_object() || doc.value("type", std::string()) != "FeatureCollection")
    throw InputError("the top level is not a GeoJSON FeatureCollection", file);
  if (!doc.contains("features") || !doc["features"].is_array())
    throw InputError("the FeatureCollection has no 'features' array", file);
  std::vector<GeoJsonLandmark> landmarks;
  const auto& features = doc["features"];
  for (std::size_t i = 0; i < features.size(); ++i) {
    landmarks.push_back(parse_feature(features[i], [&](const std::string& what) {
      return InputError(fmt::format("feature {}: {}", i, what), file);
    }));
  }
  return landmarks;
}

}  // namespace vtb::world
