#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/record/payload_text.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {
namespace {

LaserScan small_scan() {
  LaserScan scan;
  scan.range_min_m = 0.1F;
  scan.range_max_m = 81.9F;
  scan.resize(3);
  scan.azimuth_rad = {-0.1F, 0.0F, 1e-7F};
  scan.range_m = {1.2345678F, LaserScan::kNoReturn, 3.3333333F};
  scan.object_id = {1, 0, 7};
  scan.hit_class = {HitClass::kRock, HitClass::kNone, HitClass::kGround};
  return scan;
}

Image small_image() {
  Image image = Image::make(5, 3, "rgb8");
  image.fx_px = image.fy_px = 4.25;
  image.cx_px = 2.0;
  image.cy_px = 1.0 / 3.0;
  for (std::size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<std::uint8_t>(i * 17 + 3);
  return image;
}

TEST(PayloadText, LaserScanFastTextIsTheGeneralJson) {
  LaserScan scan;
  scan.range_min_m = 0.1F;
  scan.range_max_m = 81.9F;
  scan.resize(5);
  scan.azimuth_rad = {-1.5707964F, -0.1F, 0.0F, 1e-7F, 1.5707964F};
  scan.elevation_rad = {0.0F, 0.25F, -0.3F, 0.0F, 0.0F};
  scan.range_m = {1.2345678F, LaserScan::kNoReturn, 80.0F, 0.1F, 3.3333333F};
  scan.reflectivity = {0.3F, 0.0F, 0.123456F, 1.0F, 0.5F};
  scan.object_id = {1, 0, 4294967295U, 7, 0};
  scan.hit_class = {HitClass::kRock, HitClass::kNone, HitClass::kTree, HitClass::kGround, HitClass::kOther};
  std::string text;
  append_laser_scan_text(scan, text);
  // The fast text is ordinary JSON that the general decoder reads to the same scan.
  EXPECT_EQ(PayloadTraits<LaserScan>::from_json(nlohmann::json::parse(text)), scan);
  EXPECT_EQ(parse_laser_scan_text(text), scan) << "bit-exact round trip";
  EXPECT_EQ(parse_laser_scan_text(PayloadTraits<LaserScan>::to_json(scan).dump(2)), scan);
  EXPECT_THROW((void)parse_laser_scan_text("{\"range_min_m\": 1}"), InputError);
  EXPECT_THROW((void)parse_laser_scan_text(text.substr(0, text.size() - 3)), InputError);
  std::string extra = text;
  extra.insert(1, "\"bogus\":1,");
  EXPECT_THROW((void)parse_laser_scan_text(extra), InputError);
}

TEST(PayloadText, LaserScanTextIsRightWhenBeamDirectionsChangeBetweenScans) {
  // append_laser_scan_text caches the text of repeated azimuth/elevation arrays: a scan whose directions
  // differ from the previous ones' must still be written as itself.
  std::vector<LaserScan> scans;
  for (int k = 0; k < 6; ++k) {
    LaserScan scan;
    scan.resize(4);
    for (std::size_t i = 0; i < 4; ++i) {
      scan.azimuth_rad[i] = static_cast<float>(i) * (k % 3 == 0 ? 0.25F : 0.5F) + (k == 4 ? 1e-7F : 0.0F);
      scan.elevation_rad[i] = k % 2 == 0 ? 0.0F : -0.125F * static_cast<float>(i);
      scan.range_m[i] = 1.0F + static_cast<float>(k * 4 + static_cast<int>(i)) / 3.0F;
    }
    scans.push_back(scan);
  }
  for (const auto& scan : scans) {
    std::string text;
    append_laser_scan_text(scan, text);
    EXPECT_EQ(parse_laser_scan_text(text), scan);
    EXPECT_EQ(PayloadTraits<LaserScan>::from_json(nlohmann::json::parse(text)), scan);
  }
}

TEST(PayloadText, ImageFastTextIsTheGeneralJson) {
  const Image image = small_image();
  std::string text;
  append_image_text(image, text);
  EXPECT_EQ(nlohmann::json::parse(text), PayloadTraits<Image>::to_json(image)) << "the fast text is the same JSON";
  EXPECT_EQ(parse_image_text(text), image);
  EXPECT_THROW((void)parse_image_text("{\"width\": 4"), InputError);
}

TEST(PayloadText, LaserScansAndImagesTakeTheirFastCodecs) {
  const LaserScan scan = small_scan();
  std::string fast;
  append_laser_scan_text(scan, fast);
  std::string text;
  append_payload_text(payload_type<LaserScan>(), &scan, text);
  EXPECT_EQ(text, fast);
  EXPECT_NE(text, PayloadTraits<LaserScan>::to_json(scan).dump()) << "members in the schema's order, floats in their shortest form";
  const auto back = std::static_pointer_cast<const LaserScan>(parse_payload_text(payload_type<LaserScan>(), text));
  EXPECT_EQ(*back, scan);

  const Image image = small_image();
  std::string image_fast;
  append_image_text(image, image_fast);
  std::string image_text;
  append_payload_text(payload_type<Image>(), &image, image_text);
  EXPECT_EQ(image_text, image_fast);
  EXPECT_NE(image_text, PayloadTraits<Image>::to_json(image).dump()) << "members in the schema's order, doubles in std::to_chars form";
  EXPECT_EQ(*std::static_pointer_cast<const Image>(parse_payload_text(payload_type<Image>(), image_text)), image);
}

TEST(PayloadText, OtherTypesGoThroughNlohmannJson) {
  const Odometry odometry{0.1, -0.2, {1.0 / 3.0, 2.0, 0.3}, 10.0};
  std::string text = "prefix";
  append_payload_text(payload_type<Odometry>(), &odometry, text);
  EXPECT_EQ(text, "prefix" + PayloadTraits<Odometry>::to_json(odometry).dump());
  const auto back = std::static_pointer_cast<const Odometry>(
      parse_payload_text(payload_type<Odometry>(), text.substr(std::string("prefix").size())));
  EXPECT_EQ(*back, odometry);
  EXPECT_THROW((void)parse_payload_text(payload_type<Odometry>(), "{\"x\": 1}"), InputError);
  EXPECT_THROW((void)parse_payload_text(payload_type<Odometry>(), "{"), nlohmann::json::parse_error);
}

// Issue #20: a number that is not finite is never written as a silent null (an odometry pose of
// +inf from an overflow used to be recorded as "x":null); the explicit nulls of a laser scan stay.
TEST(PayloadText, ANumberThatIsNotFiniteIsAnErrorNotANull) {
  Odometry odometry{0.1, -0.2, {1.0, 2.0, 0.3}, 10.0};
  odometry.pose.x = std::numeric_limits<double>::infinity();
  std::string text;
  try {
    append_payload_text(payload_type<Odometry>(), &odometry, text);
    ADD_FAILURE() << "no error; wrote " << text;
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("vtb.Odometry"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("inf"), std::string::npos) << e.what();
  }
  odometry.pose.x = 1.0;
  odometry.distance_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(append_payload_text(payload_type<Odometry>(), &odometry, text), RuntimeError);

  LaserScan scan;
  scan.resize(2);
  scan.range_m = {1.0F, LaserScan::kNoReturn};
  text.clear();
  append_payload_text(payload_type<LaserScan>(), &scan, text);
  EXPECT_NE(text.find("\"range_m\":[1,null]"), std::string::npos) << text;
  scan.range_max_m = std::numeric_limits<float>::quiet_NaN();  // a scalar has no "none" meaning
  EXPECT_THROW(append_payload_text(payload_type<LaserScan>(), &scan, text), RuntimeError);
}

}  // namespace
}  // namespace vtb::record
