// GeoJSON landmark files: RFC 7946 longitude/latitude coordinates, the local position kept in the
// properties, and the reader taking back exactly what the writer wrote.

#include "vtb/world/geojson.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "vtb/core/error.hpp"
#include "vtb/world/landmarks.hpp"

namespace vtb::world {
namespace {

using nlohmann::json;

TEST(GeoJson, CoordinatesAreLongitudeLatitudeOfTheLocalPosition) {
  // On a sphere of Earth's mean radius about (0 N, 0 E): 1 km east is 0.0089932160591873 deg of
  // longitude, 2 km north 0.0179864321183746 deg of latitude.
  GeodeticOrigin origin;
  origin.latitude_deg = 0.0;
  origin.longitude_deg = 0.0;
  origin.altitude_m = 10.0;
  origin.radius_m = 6'371'000.0;
  const std::vector<GeoJsonLandmark> in{{7, "rock", Vec3(1000.0, 2000.0, 1.5), 0.8, 0.3, 0.0}};
  const json doc = json::parse(landmarks_to_geojson(in, geodetic_mapping(origin)));
  ASSERT_EQ(doc["features"].size(), 1U);
  const json& f = doc["features"][0];
  const json& c = f["geometry"]["coordinates"];
  EXPECT_NEAR(c[0].get<double>(), 0.0089932160591873, 1e-15);  // longitude first (RFC 7946)
  EXPECT_NEAR(c[1].get<double>(), 0.0179864321183746, 1e-15);
  EXPECT_DOUBLE_EQ(c[2].get<double>(), 11.5);
  EXPECT_EQ(f["properties"]["x_m"], 1000.0);
  EXPECT_EQ(f["properties"]["y_m"], 2000.0);
  EXPECT_EQ(f["properties"]["z_m"], 1.5);
  EXPECT_NE(doc["vtb_coordinates"].get<std::string>().find("radius 6371000"), std::string::npos);
  // At 60 N a degree of longitude is half as long.
  origin.latitude_deg = 60.0;
  const json north = json::parse(landmarks_to_geojson(in, geodetic_mapping(origin)));
  EXPECT_NEAR(north["features"][0]["geometry"]["coordinates"][0].get<double>(), 2 * 0.0089932160591873, 1e-13);
}

TEST(GeoJson, ReaderTakesTheLocalPositionBackExactly) {
  const std::vector<GeoJsonLandmark> in{{1, "tree", Vec3(-12.345678901234567, 98.76543210987654, 0.1), 0.3, 12.0, 0.5},
                                        {2, "rock", Vec3(0.1, 0.2, 0.3), std::nullopt, std::nullopt, std::nullopt}};
  const auto out = landmarks_from_geojson(landmarks_to_geojson(in, geodetic_mapping(GeodeticOrigin{})), "mem.geojson");
  ASSERT_EQ(out.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(out[i].id, in[i].id);
    EXPECT_EQ(out[i].landmark_class, in[i].landmark_class);
    EXPECT_EQ(out[i].position_m, in[i].position_m);
    EXPECT_EQ(out[i].diameter_m, in[i].diameter_m);
    EXPECT_EQ(out[i].height_m, in[i].height_m);
    EXPECT_EQ(out[i].sigma_xy_m, in[i].sigma_xy_m);
  }
  // A file without the local position (by hand, or an older vtb): the coordinates are local metres.
  const auto legacy = landmarks_from_geojson(
      R"({"type":"FeatureCollection","features":[{"type":"Feature","geometry":{"type":"Point","coordinates":[3,4]},)"
      R"("properties":{"id":5,"class":"tree","sigma_xy":0.5}}]})",
      "legacy.geojson");
  ASSERT_EQ(legacy.size(), 1U);
  EXPECT_EQ(legacy[0].position_m, Vec3(3.0, 4.0, 0.0));
  EXPECT_THROW((void)landmarks_from_geojson(
                   R"({"type":"FeatureCollection","features":[{"type":"Feature","geometry":{"type":"Point","coordinates":[3,4]},)"
                   R"("properties":{"id":5,"class":"tree","x_m":1}}]})",
                   "half.geojson"),
               InputError);
}

TEST(GeoJson, TheCatalogueRoundTripsThroughTheSameCodec) {
  LandmarkCatalogue c;
  c.add({3, ObjectClass::crater, Vec3(10.25, -4.5, -0.75), 6.0, 0.8, 0.0});
  c.add({4, ObjectClass::tree, Vec3(1.0 / 3.0, 2.0 / 3.0, 0.0), 0.4, 18.0, 0.2});
  const std::string text = catalogue_to_geojson(c);
  EXPECT_EQ(catalogue_from_geojson(text, "c.geojson"), c);
  // The default origin is the recorder's (Jezero crater): the coordinates are degrees there.
  const json doc = json::parse(text);
  EXPECT_NEAR(doc["features"][0]["geometry"]["coordinates"][0].get<double>(), GeodeticOrigin{}.longitude_deg, 1e-3);
  EXPECT_NEAR(doc["features"][0]["geometry"]["coordinates"][1].get<double>(), GeodeticOrigin{}.latitude_deg, 1e-3);
}

}  // namespace
}  // namespace vtb::world
