#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/landmark_map.hpp"

using vtb::InputError;
using vtb::localization::LandmarkMap;

namespace {

LandmarkMap sample_map() {
  LandmarkMap m;
  vtb::RandomStream rng(7);
  for (std::uint32_t i = 0; i < 50; ++i) {
    const char* cls = i % 3 == 0 ? "tree" : (i % 3 == 1 ? "rock" : "big, \"odd\" crater");
    m.add(i + 1, cls, rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), rng.uniform(-10, 10), rng.uniform(0, 2),
          rng.uniform(0, 20), rng.uniform(0.1, 1.5));
  }
  return m;
}

// Message of the InputError thrown by `f` (fails the test if none is thrown).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return {};
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("vtb_loc_" + std::to_string(::getpid()) + "_" + name);
}

}  // namespace

TEST(LandmarkMap, InternsClasses) {
  LandmarkMap m;
  EXPECT_EQ(m.intern_class("tree"), 0);
  EXPECT_EQ(m.intern_class("rock"), 1);
  EXPECT_EQ(m.intern_class("tree"), 0);
  EXPECT_EQ(m.find_class("rock"), std::optional<vtb::localization::ClassId>(1));
  EXPECT_FALSE(m.find_class("crater"));
  m.add(5, "crater", 1, 2, 3, 4, 5, 0.5);
  EXPECT_EQ(m.class_name(m[0].class_id), "crater");
  EXPECT_EQ(m.count(m[0].class_id), 1U);
  EXPECT_EQ(m.find(5), std::optional<std::size_t>(0));
}

TEST(LandmarkMap, CsvRoundTripIsExact) {
  const LandmarkMap m = sample_map();
  const LandmarkMap back = LandmarkMap::from_csv(m.to_csv(), "mem.csv");
  EXPECT_EQ(back, m);
  const auto path = temp_path("map.csv");
  m.write(path);
  EXPECT_EQ(LandmarkMap::read(path), m);
  std::filesystem::remove(path);
}

TEST(LandmarkMap, GeoJsonRoundTripIsExact) {
  const LandmarkMap m = sample_map();
  EXPECT_EQ(LandmarkMap::from_geojson(m.to_geojson(), "mem.geojson"), m);
  const auto path = temp_path("map.geojson");
  m.write(path);
  EXPECT_EQ(LandmarkMap::read(path), m);
  std::filesystem::remove(path);
}

TEST(LandmarkMap, CsvAcceptsAnyColumnOrderCommentsAndCrlf) {
  const std::string text =
      "# a map\r\nclass,id,sigma_xy,x,y,z,height,diameter\r\n\r\ntree,3,0.5,1,2,3,10,0.4\r\n# comment\r\nrock,4,1,5,6,7,0.3,0.8\r\n";
  const LandmarkMap m = LandmarkMap::from_csv(text, "x.csv");
  ASSERT_EQ(m.size(), 2U);
  EXPECT_EQ(m[0].id, 3U);
  EXPECT_DOUBLE_EQ(m[0].diameter, 0.4);
  EXPECT_DOUBLE_EQ(m[0].height, 10.0);
  EXPECT_EQ(m.class_name(m[1].class_id), "rock");
}

TEST(LandmarkMap, CsvErrorsNameFileAndLine) {
  const std::string header = "id,class,x,y,z,diameter,height,sigma_xy\n";
  const std::string good = "1,tree,0,0,0,0.3,5,0.5\n";
  auto err = [](const std::string& text) { return error_of([&] { (void)LandmarkMap::from_csv(text, "m.csv"); }); };
  EXPECT_NE(err(header + good + "2,tree,abc,0,0,0.3,5,0.5\n").find("m.csv:3"), std::string::npos);
  EXPECT_NE(err(header + good + "2,tree,abc,0,0,0.3,5,0.5\n").find("'x'"), std::string::npos);
  EXPECT_NE(err(header + "1,tree,nan,0,0,0.3,5,0.5\n").find("not finite"), std::string::npos);
  EXPECT_NE(err(header + "1,tree,0,inf,0,0.3,5,0.5\n").find("m.csv:2"), std::string::npos);
  EXPECT_NE(err(header + "1,tree,0,0,0\n").find("expected 8 fields"), std::string::npos);
  EXPECT_NE(err("id,class,x,y,z,diameter,height,sigma_xy,colour\n").find("unknown column 'colour'"), std::string::npos);
  EXPECT_NE(err("id,class,x,y,z,diameter,height\n").find("no 'sigma_xy' column"), std::string::npos);
  EXPECT_NE(err("id,id,class,x,y,z,diameter,height,sigma_xy\n").find("twice"), std::string::npos);
  EXPECT_TRUE(LandmarkMap::from_csv(header, "m.csv").empty());  // no rows: an empty map (the filter stays searching)
  EXPECT_NE(err("").find("empty"), std::string::npos);
  EXPECT_NE(err(header + good + good).find("duplicate landmark id 1"), std::string::npos);
  EXPECT_NE(err(header + good + "2,tree,0,0,0,-1,5,0.5\n").find("diameter"), std::string::npos);
  EXPECT_NE(err(header + "-4,tree,0,0,0,1,5,0.5\n").find("'id'"), std::string::npos);
  EXPECT_NE(err(header + "4,,0,0,0,1,5,0.5\n").find("'class' is empty"), std::string::npos);
  EXPECT_NE(err(header + "4,\"tree,0,0,0,1,5,0.5\n").find("unterminated"), std::string::npos);
}

TEST(LandmarkMap, GeoJsonErrorsNameFeature) {
  auto err = [](const std::string& text) { return error_of([&] { (void)LandmarkMap::from_geojson(text, "m.geojson"); }); };
  auto fc = [](const std::string& features) { return "{\"type\":\"FeatureCollection\",\"features\":[" + features + "]}"; };
  const std::string good =
      R"({"type":"Feature","geometry":{"type":"Point","coordinates":[1,2]},"properties":{"id":1,"class":"tree","sigma_xy":0.5}})";
  EXPECT_NE(err("{not json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(err("{not json").find("m.geojson"), std::string::npos);
  EXPECT_NE(err(R"({"type":"Feature"})").find("FeatureCollection"), std::string::npos);
  EXPECT_TRUE(LandmarkMap::from_geojson(fc(""), "m.geojson").empty());
  EXPECT_NE(err(fc(good + R"(,{"type":"Feature","geometry":{"type":"LineString","coordinates":[[1,2],[3,4]]},"properties":{}})"))
                .find("feature 1: geometry is not a Point"),
            std::string::npos);
  EXPECT_NE(err(fc(R"({"type":"Feature","geometry":{"type":"Point","coordinates":[1,2]},"properties":{"class":"tree","sigma_xy":0.5}})"))
                .find("feature 0: property 'id' is missing"),
            std::string::npos);
  EXPECT_NE(err(fc(R"({"type":"Feature","geometry":{"type":"Point","coordinates":[1]},"properties":{"id":1,"class":"tree","sigma_xy":0.5}})"))
                .find("coordinates"),
            std::string::npos);
  EXPECT_NE(err(fc(R"({"type":"Feature","geometry":{"type":"Point","coordinates":[1,2]},"properties":{"id":1,"class":"tree","sigma_xy":"x"}})"))
                .find("'sigma_xy' is not a number"),
            std::string::npos);
  EXPECT_NE(err(fc(good + "," + good)).find("feature 1: duplicate landmark id 1"), std::string::npos);
  EXPECT_NE(err(fc(R"({"type":"Feature","geometry":{"type":"Point","coordinates":[1,2]},"properties":{"id":1,"class":"tree","sigma_xy":-1}})"))
                .find("sigma_xy"),
            std::string::npos);
  // diameter / height are optional; extra properties are ignored.
  const auto m = LandmarkMap::from_geojson(
      fc(R"({"type":"Feature","geometry":{"type":"Point","coordinates":[1,2,3]},"properties":{"id":7,"class":"rock","sigma_xy":0.5,"note":"x"}})"),
      "ok");
  ASSERT_EQ(m.size(), 1U);
  EXPECT_EQ(m[0].diameter, 0.0);
  EXPECT_EQ(m[0].z, 3.0);
}

TEST(LandmarkMap, AddRejectsBadValues) {
  LandmarkMap m;
  EXPECT_THROW(m.add(1, "tree", std::nan(""), 0, 0, 0, 0, 0), InputError);
  EXPECT_THROW(m.add(1, "tree", 0, std::numeric_limits<double>::infinity(), 0, 0, 0, 0), InputError);
  EXPECT_THROW(m.add(1, "", 0, 0, 0, 0, 0, 0), InputError);
  EXPECT_EQ(m.class_count(), 0U);  // rejected landmarks leave no class behind
  EXPECT_THROW(m.add(vtb::localization::Landmark{1, 3}), InputError);  // class id not interned
}

TEST(LandmarkMap, FileErrors) {
  EXPECT_THROW((void)LandmarkMap::read("/nonexistent/map.csv"), InputError);
  EXPECT_NE(error_of([] { (void)LandmarkMap::read("map.txt"); }).find(".csv, .geojson"), std::string::npos);
}

TEST(LandmarkMap, DevicesAreRefused) {
  // A map path that is a device (through a symlink with the right extension) is refused, not
  // read forever (issue #20).
  const auto link = temp_path("dev_zero.csv");
  std::filesystem::remove(link);
  std::filesystem::create_symlink("/dev/zero", link);
  EXPECT_THROW((void)LandmarkMap::read(link), InputError);
  std::filesystem::remove(link);
}
