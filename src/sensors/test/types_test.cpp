#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "vtb/core/error.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb {
namespace {

TEST(SensorTypes, LaserScanJsonRoundTripKeepsNoReturn) {
  LaserScan scan;
  scan.range_min_m = 0.1F;
  scan.range_max_m = 30.0F;
  scan.resize(3);
  scan.azimuth_rad = {-0.5F, 0.0F, 0.5F};
  scan.range_m = {1.25F, LaserScan::kNoReturn, 7.5F};
  scan.hit_class = {HitClass::kTree, HitClass::kNone, HitClass::kRock};
  scan.object_id = {12, 0, 40};
  scan.reflectivity = {0.3F, 0.0F, 0.1F};
  ASSERT_TRUE(scan.consistent());
  const auto j = PayloadTraits<LaserScan>::to_json(scan);
  EXPECT_TRUE(j["range_m"][1].is_null());
  const LaserScan back = PayloadTraits<LaserScan>::from_json(j);
  EXPECT_EQ(back, scan);
  EXPECT_FALSE(back.has_return(1));
  EXPECT_NEAR(back.point(2).x(), 7.5 * std::cos(0.5), 1e-6);
}

TEST(SensorTypes, MalformedLaserScanIsAnInputError) {
  nlohmann::json j = PayloadTraits<LaserScan>::to_json(LaserScan{});
  j["range_m"] = nlohmann::json::array({1.0});
  EXPECT_THROW(PayloadTraits<LaserScan>::from_json(j), InputError);
}

TEST(SensorTypes, OtherTypesRoundTrip) {
  const Odometry odo{0.5, 0.1, {1, 2, 0.3}, 10.0};
  EXPECT_EQ(PayloadTraits<Odometry>::from_json(PayloadTraits<Odometry>::to_json(odo)), odo);
  GpsFix fix;
  fix.status = GpsFix::Status::kEstimate;
  fix.position = {1, 2, 3};
  fix.has_heading = true;
  fix.heading_rad = 0.7;
  EXPECT_EQ(PayloadTraits<GpsFix>::from_json(PayloadTraits<GpsFix>::to_json(fix)), fix);
  const ImuSample imu{{0.1, 0.2, 0.3}, {0.0, 0.0, 3.71}};
  EXPECT_EQ(PayloadTraits<ImuSample>::from_json(PayloadTraits<ImuSample>::to_json(imu)), imu);
  const SunDirection sun{true, {0.0, 0.6, 0.8}};
  EXPECT_EQ(PayloadTraits<SunDirection>::from_json(PayloadTraits<SunDirection>::to_json(sun)), sun);
  EXPECT_EQ(parse_hit_class("tree"), HitClass::kTree);
  EXPECT_THROW((void)parse_hit_class("trunk"), InputError);
}

}  // namespace
}  // namespace vtb

namespace vtb {
namespace {

TEST(SensorTypes, ImageRoundTripsThroughBase64) {
  Image image = Image::make(5, 3, "rgb8");
  image.fx_px = image.fy_px = 4.25;
  image.cx_px = 2.0;
  image.cy_px = 1.0;
  for (std::size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<std::uint8_t>(i * 17 + 3);
  const nlohmann::json j = PayloadTraits<Image>::to_json(image);
  ASSERT_TRUE(j["data"].is_string());
  EXPECT_EQ(j["data"].get<std::string>().size(), 60u);  // 45 bytes -> 60 base64 characters
  EXPECT_EQ(j["step"], 15);
  EXPECT_EQ(PayloadTraits<Image>::from_json(j), image);
  // Depth: floats survive bit for bit, NaN included.
  Image depth = Image::make(2, 2, "32FC1");
  const float values[4] = {1.5F, std::numeric_limits<float>::quiet_NaN(), 1e-7F, 123.456F};
  std::memcpy(depth.data.data(), values, sizeof values);
  const Image back = PayloadTraits<Image>::from_json(PayloadTraits<Image>::to_json(depth));
  EXPECT_EQ(back.data, depth.data);
  EXPECT_FLOAT_EQ(back.depth_at(1, 1), 123.456F);
  EXPECT_TRUE(std::isnan(back.depth_at(1, 0)));
}

TEST(SensorTypes, MalformedImageIsAnInputError) {
  const Image image = Image::make(4, 2, "mono8");
  nlohmann::json j = PayloadTraits<Image>::to_json(image);
  nlohmann::json short_data = j;
  short_data["data"] = "AAAA";  // 3 bytes, not 8
  EXPECT_THROW((void)PayloadTraits<Image>::from_json(short_data), InputError);
  nlohmann::json bad_encoding = j;
  bad_encoding["encoding"] = "yuv422";
  EXPECT_THROW((void)PayloadTraits<Image>::from_json(bad_encoding), InputError);
  nlohmann::json bad_step = j;
  bad_step["step"] = 3;
  EXPECT_THROW((void)PayloadTraits<Image>::from_json(bad_step), InputError);
  EXPECT_THROW((void)Image::make(2, 2, "bgr16"), InputError);
}

}  // namespace
}  // namespace vtb
