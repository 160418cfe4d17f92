#include "vtb/world/landmarks.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "vtb/core/error.hpp"

namespace vtb::world {
namespace {

LandmarkCatalogue sample() {
  LandmarkCatalogue c;
  c.add({1, ObjectClass::rock, Vec3(1.5, -2.25, 0.125), 0.4, 0.2, 0.0});
  c.add({2, ObjectClass::crater, Vec3(-10.0 / 3.0, 7.1, -1.0), 12.0, 2.88, 0.0});
  c.add({3, ObjectClass::tree, Vec3(0.1, 0.2, 0.3), 0.35, 9.0, 0.05});
  c.add({4, ObjectClass::hill, Vec3(30.0, 40.0, 5.0), 40.0, 5.0, 0.0});
  c.add({5, ObjectClass::clutter, Vec3(1e-9, -1e9, 0.0), 0.3, 0.2, 0.0});
  return c;
}

std::filesystem::path temp_file(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "vtb_world_test";
  std::filesystem::create_directories(dir);
  return dir / name;
}

TEST(LandmarkCatalogue, CsvRoundTripIsExact) {
  const LandmarkCatalogue c = sample();
  const auto path = temp_file("catalogue.csv");
  write_catalogue(path, c);
  const LandmarkCatalogue back = read_catalogue(path);
  EXPECT_EQ(back, c);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "id,class,x,y,z,diameter,height,sigma_xy");
}

TEST(LandmarkCatalogue, GeoJsonRoundTripIsExact) {
  const LandmarkCatalogue c = sample();
  const auto path = temp_file("catalogue.geojson");
  write_catalogue(path, c);
  EXPECT_EQ(read_catalogue(path), c);
}

TEST(LandmarkCatalogue, QueriesByIdAndClass) {
  const LandmarkCatalogue c = sample();
  ASSERT_NE(c.find(3), nullptr);
  EXPECT_EQ(c.find(3)->cls, ObjectClass::tree);
  EXPECT_EQ(c.find(99), nullptr);
  EXPECT_EQ(c.count(ObjectClass::rock), 1u);
  EXPECT_EQ(c.of_class(ObjectClass::hill).size(), 1u);
}

TEST(LandmarkCatalogue, BadCsvNamesFileAndLine) {
  const std::string text = "id,class,x,y,z,diameter,height,sigma_xy\n1,rock,0,0,0,1,0.5,0\n2,rokc,0,0,0,1,0.5,0\n";
  try {
    (void)catalogue_from_csv(text, "map.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("map.csv:3"), std::string::npos) << e.what();
    EXPECT_NE(e.suggestion().find("rock"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)catalogue_from_csv("id,class,x\n", "a.csv"), InputError);
  EXPECT_THROW((void)catalogue_from_csv("id,class,x,y,z,diameter,height,sigma_xy\n1,rock,0,0,zz,1,1,0\n", "a.csv"),
               InputError);
  EXPECT_THROW((void)catalogue_from_csv("id,class,x,y,z,diameter,height,sigma_xy\n1,rock,0,0,0,1,1\n", "a.csv"),
               InputError);
  EXPECT_THROW(
      (void)catalogue_from_csv("id,class,x,y,z,diameter,height,sigma_xy\n1,rock,0,0,0,1,1,0\n1,tree,0,0,0,1,1,0\n", "a.csv"),
      InputError);
}

TEST(LandmarkCatalogue, BadGeoJsonAndExtensionAreInputErrors) {
  EXPECT_THROW((void)catalogue_from_geojson("{\"type\":\"Feature\"}", "a.geojson"), InputError);
  EXPECT_THROW((void)catalogue_from_geojson("not json", "a.geojson"), InputError);
  EXPECT_THROW((void)catalogue_from_geojson(
                   R"({"type":"FeatureCollection","features":[{"type":"Feature","geometry":{"type":"Point","coordinates":[1,2,3]},"properties":{"class":"rock"}}]})",
                   "a.geojson"),
               InputError);
  EXPECT_THROW(write_catalogue(temp_file("catalogue.txt"), sample()), InputError);
  EXPECT_THROW((void)read_catalogue(temp_file("does_not_exist.csv")), InputError);
}

TEST(LandmarkCatalogue, DevicesAreRefused) {
  // A catalogue path that is a device (through a symlink with the right extension) is refused,
  // not read forever (issue #20).
  const auto link = std::filesystem::temp_directory_path() / "vtb_landmarks_dev_zero.csv";
  std::filesystem::remove(link);
  std::filesystem::create_symlink("/dev/zero", link);
  EXPECT_THROW((void)read_catalogue(link), InputError);
  std::filesystem::remove(link);
}

}  // namespace
}  // namespace vtb::world
