#include <gtest/gtest.h>

#include <numbers>

#include <yaml-cpp/yaml.h>

#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"
#include "vtb/record/foxglove.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {
namespace {

using nlohmann::json;

template <class T>
AnySample sample(TimeNs stamp, const char* frame, T value) {
  return AnySample::from(make_sample(stamp, Frame(frame), std::move(value)));
}

const FoxgloveView* find_view(const std::vector<FoxgloveView>& views, std::string_view schema) {
  for (const auto& v : views) {
    if (v.schema_name == schema) return &v;
  }
  return nullptr;
}

void expect_transform(const json& t, const std::string& parent, const std::string& child, const Vec3& translation,
                      const Quaternion& rotation) {
  ASSERT_TRUE(t.contains("timestamp") && t["timestamp"].contains("sec") && t["timestamp"].contains("nsec"));
  EXPECT_EQ(t["parent_frame_id"], parent);
  EXPECT_EQ(t["child_frame_id"], child);
  EXPECT_NEAR(t["translation"]["x"].get<double>(), translation.x(), 1e-12);
  EXPECT_NEAR(t["translation"]["y"].get<double>(), translation.y(), 1e-12);
  EXPECT_NEAR(t["translation"]["z"].get<double>(), translation.z(), 1e-12);
  // q and -q are the same rotation.
  const double sign = t["rotation"]["w"].get<double>() * rotation.w() < 0.0 ? -1.0 : 1.0;
  EXPECT_NEAR(t["rotation"]["x"].get<double>(), sign * rotation.x(), 1e-12);
  EXPECT_NEAR(t["rotation"]["y"].get<double>(), sign * rotation.y(), 1e-12);
  EXPECT_NEAR(t["rotation"]["z"].get<double>(), sign * rotation.z(), 1e-12);
  EXPECT_NEAR(t["rotation"]["w"].get<double>(), sign * rotation.w(), 1e-12);
}

TEST(FoxgloveViews, TruePoseGivesFrameTransformsWithTheSensorMounts) {
  FoxgloveOptions options;
  Isometry3 T_base_laser = Isometry3::Identity();
  T_base_laser.translation() = Vec3(0.4, 0.0, 0.9);
  T_base_laser.linear() = Eigen::AngleAxisd(0.2, Vec3::UnitY()).toRotationMatrix();  // pitched down 0.2 rad
  options.mounts = {{"laser_front", T_base_laser}, {"gps", Isometry3(Eigen::Translation3d(0.0, 0.1, 1.5))}};

  Pose3DWithCovariance truth;
  truth.position = {10.0, -20.0, 3.0};
  const Quaternion yaw_90(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()));
  truth.orientation = {yaw_90.w(), yaw_90.x(), yaw_90.y(), yaw_90.z()};

  const auto first = sample(1'500'000'000, "world", truth);
  const auto views = foxglove_views(first, "rover", "truth", options);
  ASSERT_EQ(views.size(), 2U);
  ASSERT_NE(find_view(views, "foxglove.PoseInFrame"), nullptr);
  const FoxgloveView* tf = find_view(views, "foxglove.FrameTransforms");
  ASSERT_NE(tf, nullptr);
  EXPECT_EQ(tf->topic_suffix, "/foxglove/transforms");
  EXPECT_EQ(tf->schema["title"], "foxglove.FrameTransforms");
  const json& item = tf->schema["properties"]["transforms"]["items"]["properties"];
  for (const char* field : {"timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"}) {
    EXPECT_TRUE(item.contains(field)) << field;
  }

  // First message: the pose and both mounts.
  const json m0 = tf->convert(first);
  ASSERT_EQ(m0["transforms"].size(), 3U);
  expect_transform(m0["transforms"][0], "world", "base_link", Vec3(10.0, -20.0, 3.0), yaw_90);
  EXPECT_EQ(m0["transforms"][0]["timestamp"]["sec"], 1);
  EXPECT_EQ(m0["transforms"][0]["timestamp"]["nsec"], 500'000'000);
  expect_transform(m0["transforms"][1], "base_link", "laser_front", Vec3(0.4, 0.0, 0.9),
                   Quaternion(Eigen::AngleAxisd(0.2, Vec3::UnitY())));
  expect_transform(m0["transforms"][2], "base_link", "gps", Vec3(0.0, 0.1, 1.5), Quaternion::Identity());
  // 0.1 s later: only the pose; a second after the mounts were sent: the mounts again.
  EXPECT_EQ(tf->convert(sample(1'600'000'000, "world", truth))["transforms"].size(), 1U);
  EXPECT_EQ(tf->convert(sample(2'400'000'000, "world", truth))["transforms"].size(), 1U);
  EXPECT_EQ(tf->convert(sample(2'500'000'000, "world", truth))["transforms"].size(), 3U);

  // A pose on another port (an estimate) is a PoseInFrame only, not a transform.
  const auto estimate_views = foxglove_views(first, "localizer", "pose", options);
  ASSERT_EQ(estimate_views.size(), 1U);
  EXPECT_EQ(estimate_views[0].schema_name, "foxglove.PoseInFrame");
  EXPECT_EQ(estimate_views[0].topic_suffix, "/foxglove");
}

TEST(FoxgloveViews, GpsFixGivesLocationFixAboutTheGeodeticOrigin) {
  FoxgloveOptions options;
  options.origin.latitude_deg = 10.0;
  options.origin.longitude_deg = 20.0;
  options.origin.altitude_m = -2500.0;
  options.origin.radius_m = 1000.0 * 180.0 / std::numbers::pi;  // 1000 m of arc per degree
  GpsFix fix;
  fix.status = GpsFix::Status::kFix;
  fix.position = {1000.0 * std::cos(10.0 * std::numbers::pi / 180.0), 500.0, 12.0};  // 1 deg east, 0.5 deg north
  fix.covariance = {4.0, 0, 0, 0, 9.0, 0, 0, 0, 16.0};

  const auto first = sample(2'000'000'000, "world", fix);
  const auto views = foxglove_views(first, "gps", "fix", options);
  ASSERT_EQ(views.size(), 2U);
  ASSERT_NE(find_view(views, "foxglove.PoseInFrame"), nullptr);
  const FoxgloveView* location = find_view(views, "foxglove.LocationFix");
  ASSERT_NE(location, nullptr);
  EXPECT_EQ(location->topic_suffix, "/foxglove/location");
  EXPECT_EQ(location->schema["title"], "foxglove.LocationFix");
  for (const char* field : {"timestamp", "frame_id", "latitude", "longitude", "altitude", "position_covariance",
                            "position_covariance_type"}) {
    EXPECT_TRUE(location->schema["properties"].contains(field)) << field;
  }

  const json m = location->convert(first);
  EXPECT_EQ(m["frame_id"], "gps");
  EXPECT_EQ(m["timestamp"]["sec"], 2);
  EXPECT_NEAR(m["latitude"].get<double>(), 10.5, 1e-12);
  EXPECT_NEAR(m["longitude"].get<double>(), 21.0, 1e-12);
  EXPECT_NEAR(m["altitude"].get<double>(), -2488.0, 1e-12);
  ASSERT_EQ(m["position_covariance"].size(), 9U);
  EXPECT_EQ(m["position_covariance"][4], 9.0);
  EXPECT_EQ(m["position_covariance_type"], 2);  // DIAGONAL_KNOWN

  fix.covariance[1] = fix.covariance[3] = 0.5;
  EXPECT_EQ(location->convert(sample(0, "world", fix))["position_covariance_type"], 3);  // KNOWN
  fix.covariance = {};
  EXPECT_EQ(location->convert(sample(0, "world", fix))["position_covariance_type"], 0);  // UNKNOWN
  fix.status = GpsFix::Status::kNoFix;
  EXPECT_TRUE(location->convert(sample(0, "world", fix)).is_null()) << "no fix, no location";
}

TEST(FoxgloveViews, GeodeticMappingDefaultsAndLimits) {
  const GeodeticOrigin mars;  // documented default: Jezero crater, Mars' mean radius
  EXPECT_DOUBLE_EQ(mars.radius_m, 3'389'500.0);
  const GeodeticPosition here = to_geodetic(mars, {0.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(here.latitude_deg, mars.latitude_deg);
  EXPECT_DOUBLE_EQ(here.longitude_deg, mars.longitude_deg);
  // 1 km north on Mars is 1000 / 3389500 rad.
  EXPECT_NEAR(to_geodetic(mars, {0.0, 1000.0, 0.0}).latitude_deg - mars.latitude_deg, 1000.0 / 3389500.0 * 180.0 / std::numbers::pi,
              1e-12);
  GeodeticOrigin dateline;
  dateline.latitude_deg = 0.0;
  dateline.longitude_deg = 179.99;
  dateline.radius_m = 6'371'000.0;
  EXPECT_NEAR(to_geodetic(dateline, {0.02 * 6'371'000.0 * std::numbers::pi / 180.0, 0.0, 0.0}).longitude_deg, -179.99, 1e-9);

  GeodeticOrigin bad;
  bad.latitude_deg = 90.0;
  EXPECT_THROW(bad.validate(), InputError);
  bad = {};
  bad.radius_m = 0.0;
  EXPECT_THROW(bad.validate(), InputError);
  EXPECT_NO_THROW(GeodeticOrigin{}.validate());
}

TEST(FoxgloveViews, RecordSectionSetsTheGeodeticOrigin) {
  const auto parse = [](const std::string& text) {
    return parse_record_section(ScenarioValue{YAML::Load(text), {}}, "s.yaml");
  };
  const RecordOptions o = parse("{file: r.mcap, geodetic_origin: {latitude_deg: 48.1, longitude_deg: 11.6, radius_m: 6371000}}");
  EXPECT_DOUBLE_EQ(o.geodetic_origin.latitude_deg, 48.1);
  EXPECT_DOUBLE_EQ(o.geodetic_origin.longitude_deg, 11.6);
  EXPECT_DOUBLE_EQ(o.geodetic_origin.radius_m, 6371000.0);
  EXPECT_DOUBLE_EQ(o.geodetic_origin.altitude_m, 0.0);
  EXPECT_DOUBLE_EQ(parse("{file: r.mcap}").geodetic_origin.latitude_deg, GeodeticOrigin{}.latitude_deg);
  EXPECT_THROW((void)parse("{file: r.mcap, geodetic_origin: {lat: 1}}"), InputError);
  EXPECT_THROW((void)parse("{file: r.mcap, geodetic_origin: {latitude_deg: 95}}"), InputError);
  EXPECT_THROW((void)parse("{file: r.mcap, geodetic_origin: 3}"), InputError);
}

}  // namespace
}  // namespace vtb::record
