#include <gtest/gtest.h>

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
