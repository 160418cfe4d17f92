#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>

#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include "vtb/board/types.hpp"
#include "vtb/core/base64.hpp"
#include "vtb/core/error.hpp"
#include "vtb/record/foxglove.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/record/recording.hpp"
#include "vtb/sensors/filter_statistics.hpp"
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

TEST(FoxgloveViews, MovingLinksGiveFrameTransformsOfTheSamplesPose) {
  Pose3DWithCovariance truth;
  truth.position = {10.0, -20.0, 3.0};
  const Quaternion yaw_90(Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()));
  truth.orientation = {yaw_90.w(), yaw_90.x(), yaw_90.y(), yaw_90.z()};
  const auto first = sample(1'500'000'000, "world", truth);

  // The truth: base_link_truth in the sample's own frame, and (rule 4 of recording_frames.hpp)
  // odom -> base_link through the fixed world -> map -> odom (here odom is 1 m east of world).
  auto fixed = std::make_shared<FrameTree>();
  fixed->add(FrameLink{"world", "map", Isometry3::Identity(), "rover"});
  fixed->add(FrameLink{"map", "odom", Isometry3(Eigen::Translation3d(1.0, 0.0, 0.0)), "test"});
  TopicFrames frames;
  frames.moving = {{"", "base_link_truth"}, {"odom", "base_link"}};
  frames.fixed = fixed;
  const auto views = foxglove_views(first, frames, FoxgloveOptions{});
  ASSERT_EQ(views.size(), 2U);
  const FoxgloveView* pose = find_view(views, "foxglove.PoseInFrame");
  ASSERT_NE(pose, nullptr);
  EXPECT_EQ(pose->convert(first)["frame_id"], "world") << "a view names the sample's frame";
  const FoxgloveView* tf = find_view(views, "foxglove.FrameTransforms");
  ASSERT_NE(tf, nullptr);
  EXPECT_EQ(tf->topic_suffix, "/foxglove/transforms");
  EXPECT_EQ(tf->schema["title"], "foxglove.FrameTransforms");
  const json& item = tf->schema["properties"]["transforms"]["items"]["properties"];
  for (const char* field : {"timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"}) {
    EXPECT_TRUE(item.contains(field)) << field;
  }
  const json m0 = tf->convert(first);
  ASSERT_EQ(m0["transforms"].size(), 2U);
  expect_transform(m0["transforms"][0], "world", "base_link_truth", Vec3(10.0, -20.0, 3.0), yaw_90);
  EXPECT_EQ(m0["transforms"][0]["timestamp"]["sec"], 1);
  EXPECT_EQ(m0["transforms"][0]["timestamp"]["nsec"], 500'000'000);
  expect_transform(m0["transforms"][1], "odom", "base_link", Vec3(9.0, -20.0, 3.0), yaw_90);

  // Odometry: odom -> base_link in the plane.
  Odometry odometry;
  odometry.pose = Pose2{2.0, 3.0, std::numbers::pi / 2};
  const auto odo = sample(0, "odom", odometry);
  TopicFrames dead_reckoning;
  dead_reckoning.moving = {{"odom", "base_link"}};
  const auto odo_views = foxglove_views(odo, dead_reckoning, FoxgloveOptions{});
  ASSERT_EQ(odo_views.size(), 2U);
  EXPECT_EQ(odo_views[0].convert(odo)["frame_id"], "odom");
  expect_transform(odo_views[1].convert(odo)["transforms"][0], "odom", "base_link", Vec3(2.0, 3.0, 0.0), yaw_90);

  // Without moving links a pose is a PoseInFrame only.
  const auto estimate_views = foxglove_views(first, TopicFrames{}, FoxgloveOptions{});
  ASSERT_EQ(estimate_views.size(), 1U);
  EXPECT_EQ(estimate_views[0].schema_name, "foxglove.PoseInFrame");
  EXPECT_EQ(estimate_views[0].topic_suffix, "/foxglove");
}

TEST(FoxgloveViews, FixedTransformsAreRepeatedSoThatASeekFindsThem) {
  FrameTree tree;
  Isometry3 T_base_laser = Isometry3::Identity();
  T_base_laser.translation() = Vec3(0.4, 0.0, 0.9);
  T_base_laser.linear() = Eigen::AngleAxisd(0.2, Vec3::UnitY()).toRotationMatrix();  // pitched down 0.2 rad
  tree.add(FrameLink{"base_link", "laser_front", T_base_laser, "laser_front"});
  tree.add(FrameLink{"base_link", "gps", Isometry3(Eigen::Translation3d(0.0, 0.1, 1.5)), "gps"});
  FixedTransforms fixed(tree, kNsPerSecond);
  EXPECT_EQ(FixedTransforms::kTopic, "frames/foxglove/transforms");
  EXPECT_EQ(FixedTransforms::schema()["title"], "foxglove.FrameTransforms");
  const json m0 = fixed.due(1'500'000'000);
  ASSERT_EQ(m0["transforms"].size(), 2U);
  expect_transform(m0["transforms"][0], "base_link", "laser_front", Vec3(0.4, 0.0, 0.9),
                   Quaternion(Eigen::AngleAxisd(0.2, Vec3::UnitY())));
  expect_transform(m0["transforms"][1], "base_link", "gps", Vec3(0.0, 0.1, 1.5), Quaternion::Identity());
  // 0.1 s later: nothing; a second after the last: again; time going back: again.
  EXPECT_TRUE(fixed.due(1'600'000'000).is_null());
  EXPECT_TRUE(fixed.due(2'400'000'000).is_null());
  EXPECT_EQ(fixed.due(2'500'000'000)["transforms"].size(), 2U);
  EXPECT_EQ(fixed.due(2'000'000'000)["transforms"].size(), 2U);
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
  TopicFrames antenna;
  antenna.location_frame = "gps";
  const auto views = foxglove_views(first, antenna, options);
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

namespace vtb::record {
namespace {

Image test_image(const std::string& encoding) {
  Image image = Image::make(8, 4, encoding);
  image.fx_px = image.fy_px = 6.0;
  image.cx_px = 3.5;
  image.cy_px = 1.5;
  for (std::size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<std::uint8_t>((i * 29) % 251);
  return image;
}

std::vector<std::uint8_t> decode_base64_json(const nlohmann::json& j) { return base64_decode(j.get<std::string>()); }

// The Visual GPS's candidates: one arrow per mode in the map frame (length growing with the mass),
// a label with the state and the mass; the first mode green when converged, all orange else.
TEST(FoxgloveViews, FilterStatisticsGiveOneArrowPerModeWithItsMass) {
  FilterStatistics st;
  st.mode = "global_search";
  st.state = "ambiguous";
  st.modes = {{10.0, 20.0, 0.5, 0.6}, {-30.0, 5.0, -2.0, 0.4}};
  const auto first = AnySample::from(make_sample(1'500'000'000, Frame("vgps"), st));
  const auto views = foxglove_views(first, TopicFrames{}, FoxgloveOptions{});
  ASSERT_EQ(views.size(), 1U);
  EXPECT_EQ(views[0].schema_name, "foxglove.SceneUpdate");
  const nlohmann::json m = views[0].convert(first);
  const auto& e = m["entities"][0];
  EXPECT_EQ(e["frame_id"], "map");
  ASSERT_EQ(e["arrows"].size(), 2U);
  EXPECT_DOUBLE_EQ(e["arrows"][0]["pose"]["position"]["x"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(e["arrows"][1]["pose"]["position"]["y"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(e["arrows"][0]["shaft_length"].get<double>(), 1.0 + 4.0 * 0.6);
  EXPECT_EQ(e["texts"][0]["text"], "ambiguous 60 %");
  EXPECT_EQ(e["texts"][1]["text"], "40 %");
  EXPECT_EQ(e["arrows"][0]["color"]["r"], 1.0);  // not converged: orange
  st.state = "converged";
  st.modes.resize(1);
  const auto converged = AnySample::from(make_sample(2'000'000'000, Frame("vgps"), st));
  EXPECT_EQ(views[0].convert(converged)["entities"][0]["arrows"][0]["color"]["g"], 0.8);
  st.modes.clear();
  EXPECT_TRUE(views[0].convert(AnySample::from(make_sample(3, Frame("vgps"), st)))["entities"][0]["arrows"].empty());
}

TEST(FoxgloveViews, ImageGivesRawImageInTheOpticalFrame) {
  const Image image = test_image("rgb8");
  const auto first = AnySample::from(make_sample(2'250'000'000, Frame("cam"), image));
  const auto views = foxglove_views(first, TopicFrames{}, FoxgloveOptions{});
  ASSERT_EQ(views.size(), 2U);
  EXPECT_EQ(views[0].topic_suffix, "/foxglove");
  EXPECT_EQ(views[0].schema_name, "foxglove.RawImage");
  EXPECT_EQ(views[0].schema["title"], "foxglove.RawImage");
  for (const char* field : {"timestamp", "frame_id", "width", "height", "encoding", "step", "data"}) {
    EXPECT_TRUE(views[0].schema["properties"].contains(field)) << field;
  }
  const nlohmann::json m = views[0].convert(first);
  EXPECT_EQ(m["timestamp"]["sec"], 2);
  EXPECT_EQ(m["timestamp"]["nsec"], 250'000'000);
  EXPECT_EQ(m["frame_id"], "cam_optical");
  EXPECT_EQ(m["width"], 8);
  EXPECT_EQ(m["height"], 4);
  EXPECT_EQ(m["encoding"], "rgb8");
  EXPECT_EQ(m["step"], 24);
  EXPECT_EQ(decode_base64_json(m["data"]), image.data);

  // Beside it, the ideal pinhole's calibration in the same optical frame.
  EXPECT_EQ(views[1].topic_suffix, "/foxglove/calibration");
  EXPECT_EQ(views[1].schema_name, "foxglove.CameraCalibration");
  for (const char* field : {"timestamp", "frame_id", "width", "height", "distortion_model", "D", "K", "R", "P"}) {
    EXPECT_TRUE(views[1].schema["properties"].contains(field)) << field;
  }
  const nlohmann::json c = views[1].convert(first);
  EXPECT_EQ(c["frame_id"], "cam_optical");
  EXPECT_EQ(c["timestamp"], m["timestamp"]);
  EXPECT_EQ(c["width"], 8);
  EXPECT_EQ(c["height"], 4);
  EXPECT_EQ(c["distortion_model"], "plumb_bob");
  EXPECT_EQ(c["D"], json::array({0.0, 0.0, 0.0, 0.0, 0.0}));
  EXPECT_EQ(c["K"], json::array({6.0, 0.0, 3.5, 0.0, 6.0, 1.5, 0.0, 0.0, 1.0}));
  EXPECT_EQ(c["R"], json::array({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}));
  EXPECT_EQ(c["P"], json::array({6.0, 0.0, 3.5, 0.0, 0.0, 6.0, 1.5, 0.0, 0.0, 0.0, 1.0, 0.0}));
}

TEST(FoxgloveViews, TofFrameGivesItsDistanceAndAmplitudeAsRawImages) {
  TofFrame f;
  f.distance = test_image("32FC1");
  f.amplitude = test_image("32FC1");
  f.amplitude.data[0] = 7;
  f.intensity = test_image("32FC1");
  f.emitter_electrons = 1e4;
  const auto first = AnySample::from(make_sample(1'000'000'000, Frame("tof"), f));
  FoxgloveOptions png;  // a ToF frame's images are floats: raw whatever the camera views are
  png.images = ImageViewFormat::kPng;
  const auto views = foxglove_views(first, TopicFrames{}, png);
  ASSERT_EQ(views.size(), 3U);
  EXPECT_EQ(views[0].topic_suffix, "/foxglove");
  EXPECT_EQ(views[0].schema_name, "foxglove.RawImage");
  EXPECT_EQ(views[1].topic_suffix, "/foxglove/amplitude");
  EXPECT_EQ(views[1].schema_name, "foxglove.RawImage");
  EXPECT_EQ(views[2].topic_suffix, "/foxglove/calibration");
  const nlohmann::json d = views[0].convert(first);
  EXPECT_EQ(d["frame_id"], "tof_optical");
  EXPECT_EQ(d["encoding"], "32FC1");
  EXPECT_EQ(decode_base64_json(d["data"]), f.distance.data);
  EXPECT_EQ(decode_base64_json(views[1].convert(first)["data"]), f.amplitude.data);
  EXPECT_EQ(views[2].convert(first)["width"], f.distance.width);
}

TEST(FoxgloveViews, ImageGivesCompressedImageWhenAskedFor) {
  FoxgloveOptions png;
  png.images = ImageViewFormat::kPng;
  for (const char* encoding : {"rgb8", "mono8"}) {
    const Image image = test_image(encoding);
    const auto first = AnySample::from(make_sample(0, Frame("cam"), image));
    const auto views = foxglove_views(first, TopicFrames{}, png);
    ASSERT_EQ(views.size(), 2U);
    EXPECT_EQ(views[0].schema_name, "foxglove.CompressedImage");
    const nlohmann::json m = views[0].convert(first);
    EXPECT_EQ(m["format"], "png");
    EXPECT_EQ(m["frame_id"], "cam_optical");
    const auto bytes = decode_base64_json(m["data"]);
    ASSERT_GT(bytes.size(), 8U);
    EXPECT_EQ(bytes[1], 'P');  // PNG signature
    // PNG is lossless: the decoded pixels (OpenCV gives BGR) are the image's.
    const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(decoded.cols, 8);
    ASSERT_EQ(decoded.rows, 4);
    const bool rgb = std::string(encoding) == "rgb8";
    ASSERT_EQ(decoded.channels(), rgb ? 3 : 1);
    for (int v = 0; v < 4; ++v) {
      for (int u = 0; u < 8; ++u) {
        for (int c = 0; c < decoded.channels(); ++c) {
          const std::uint8_t got = decoded.ptr<std::uint8_t>(v)[u * decoded.channels() + (rgb ? 2 - c : c)];
          EXPECT_EQ(got, image.data[static_cast<std::size_t>(v) * image.step + static_cast<std::size_t>(u * decoded.channels() + c)]);
        }
      }
    }
  }
  FoxgloveOptions jpeg;
  jpeg.images = ImageViewFormat::kJpeg;
  const auto first = AnySample::from(make_sample(0, Frame("cam"), test_image("rgb8")));
  const nlohmann::json m = foxglove_views(first, TopicFrames{}, jpeg)[0].convert(first);
  EXPECT_EQ(m["format"], "jpeg");
  const auto bytes = decode_base64_json(m["data"]);
  ASSERT_GT(bytes.size(), 2U);
  EXPECT_EQ(bytes[0], 0xFF);  // JPEG SOI marker
  EXPECT_EQ(bytes[1], 0xD8);
  // A depth image cannot be a PNG or JPEG view here: it stays a RawImage (32FC1).
  const auto depth = AnySample::from(make_sample(0, Frame("cam"), test_image("32FC1")));
  const auto depth_views = foxglove_views(depth, TopicFrames{}, png);
  ASSERT_EQ(depth_views.size(), 2U);
  EXPECT_EQ(depth_views[0].schema_name, "foxglove.RawImage");
  EXPECT_EQ(depth_views[0].convert(depth)["encoding"], "32FC1");
}

TEST(FoxgloveViews, RecordSectionChoosesTheImageView) {
  const auto parse = [](const std::string& text) {
    return parse_record_section(ScenarioValue{YAML::Load(text), {}}, "s.yaml");
  };
  EXPECT_EQ(parse("{file: a.mcap}").images, ImageViewFormat::kRaw);
  EXPECT_EQ(parse("{file: a.mcap, images: png}").images, ImageViewFormat::kPng);
  const RecordOptions jpeg = parse("{file: a.mcap, images: jpeg, jpeg_quality: 75}");
  EXPECT_EQ(jpeg.images, ImageViewFormat::kJpeg);
  EXPECT_EQ(jpeg.jpeg_quality, 75);
  EXPECT_THROW((void)parse("{file: a.mcap, images: gif}"), InputError);
  EXPECT_THROW((void)parse("{file: a.mcap, jpeg_quality: 0}"), InputError);
}

}  // namespace
}  // namespace vtb::record

namespace vtb::record {
namespace {

TEST(ImageRecording, ImagesReadBackBitIdenticallyForPlayback) {
  // What playback publishes is what RecordingReader decodes: the recorded images, byte for byte.
  Registry registry;
  registry.add_payload<Image>();
  const auto path = std::filesystem::temp_directory_path() / "vtb_image_recording_test.mcap";
  Image rgb = test_image("rgb8");
  Image depth = Image::make(3, 2, "32FC1");
  const float values[6] = {1.25F, std::numeric_limits<float>::quiet_NaN(), 2.5F, 1e-3F, 40.0F, 7.0F};
  std::memcpy(depth.data.data(), values, sizeof values);
  {
    RecordingWriter writer(path);
    const auto image_topic = writer.add_topic("cam.image", payload_type<Image>());
    const auto depth_topic = writer.add_topic("cam.depth", payload_type<Image>());
    writer.write(image_topic, make_sample(1'000, Frame("cam"), rgb));
    writer.write(depth_topic, make_sample(1'000, Frame("cam"), depth));
    writer.write(image_topic, make_sample(2'000, Frame("cam"), rgb));
    (void)writer.close();
  }
  RecordingReader reader(path, registry);
  ASSERT_EQ(reader.topics().size(), 2U);
  EXPECT_EQ(reader.topics()[0].schema_name, "vtb.Image");
  auto cursor = reader.samples();
  int images = 0;
  int depths = 0;
  while (auto s = cursor.next()) {
    ASSERT_EQ(s->sample.type, &payload_type<Image>());
    const auto& got = *static_cast<const Image*>(s->sample.payload.get());
    if (reader.topics()[s->topic].topic == "cam.image") {
      ++images;
      EXPECT_EQ(got, rgb);
    } else {
      ++depths;
      EXPECT_EQ(got.data, depth.data);  // NaN bytes included (operator== on floats would not say)
      EXPECT_EQ(got.encoding, "32FC1");
    }
  }
  EXPECT_EQ(images, 2);
  EXPECT_EQ(depths, 1);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace vtb::record
