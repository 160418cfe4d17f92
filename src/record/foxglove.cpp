#include "vtb/record/foxglove.hpp"

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>
#include <memory>
#include <numbers>

#include "vtb/board/types.hpp"
#include "vtb/core/base64.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

using nlohmann::json;

namespace {

constexpr std::string_view kViewSuffix = "/foxglove";
constexpr std::string_view kTransformsSuffix = "/foxglove/transforms";
constexpr std::string_view kLocationSuffix = "/foxglove/location";

json timestamp(TimeNs t) {
  const TimeNs sec = t >= 0 ? t / kNsPerSecond : -((-t + kNsPerSecond - 1) / kNsPerSecond);
  return json{{"sec", sec}, {"nsec", t - sec * kNsPerSecond}};
}

json identity_pose() {
  return json{{"position", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}}},
              {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}};
}

json yaw_pose(double x, double y, double z, double yaw) {
  return json{{"position", {{"x", x}, {"y", y}, {"z", z}}},
              {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw / 2)}, {"w", std::cos(yaw / 2)}}}};
}

// Compact schemas: the field names and types of Foxglove's well-known schemas.
json obj(json properties) { return json{{"type", "object"}, {"properties", std::move(properties)}}; }
const json kTime = obj({{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}});
const json kVec3 = obj({{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}, {"z", {{"type", "number"}}}});
const json kQuat = obj({{"x", {{"type", "number"}}},
                        {"y", {{"type", "number"}}},
                        {"z", {{"type", "number"}}},
                        {"w", {{"type", "number"}}}});
const json kPose = obj({{"position", kVec3}, {"orientation", kQuat}});
const json kNumbers = json{{"type", "array"}, {"items", {{"type", "number"}}}};

json titled(std::string title, json properties) {
  json s = obj(std::move(properties));
  s["title"] = std::move(title);
  return s;
}

bool planar(const LaserScan& scan) {
  if (scan.size() < 2) return false;
  for (float e : scan.elevation_rad) {
    if (e != 0.0F) return false;
  }
  return true;
}

json laser_scan_view(const AnySample& s) {
  const auto& scan = *static_cast<const LaserScan*>(s.payload.get());
  {
    json ranges = json::array();
    json intensities = json::array();
    for (std::size_t i = 0; i < scan.size(); ++i) {
      ranges.push_back(scan.has_return(i) ? static_cast<double>(scan.range_m[i]) : 0.0);
      intensities.push_back(scan.reflectivity[i]);
    }
    return json{{"timestamp", timestamp(s.stamp)},      {"frame_id", s.frame.name()},
                {"pose", identity_pose()},              {"start_angle", scan.azimuth_rad.front()},
                {"end_angle", scan.azimuth_rad.back()}, {"ranges", ranges},
                {"intensities", intensities}};
  }
}

// 3D scans: a point cloud of the returns, x y z reflectivity as float32.
json point_cloud_view(const AnySample& s) {
  const auto& scan = *static_cast<const LaserScan*>(s.payload.get());
  std::vector<std::uint8_t> data;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!scan.has_return(i)) continue;
    const Vec3 p = scan.point(i);
    const float values[4] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                             scan.reflectivity[i]};
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(values);
    data.insert(data.end(), bytes, bytes + sizeof(values));
  }
  json fields = json::array();
  const char* names[4] = {"x", "y", "z", "intensity"};
  for (int k = 0; k < 4; ++k) fields.push_back({{"name", names[k]}, {"offset", 4 * k}, {"type", 7}});  // 7 = FLOAT32
  return json{{"timestamp", timestamp(s.stamp)}, {"frame_id", s.frame.name()}, {"pose", identity_pose()},
              {"point_stride", 16},               {"fields", fields},           {"data", base64_encode(data)}};
}

json pose_in_frame(TimeNs t, const std::string& frame, json pose) {
  return json{{"timestamp", timestamp(t)}, {"frame_id", frame}, {"pose", std::move(pose)}};
}

json landmarks_view(const AnySample& s) {
  const auto& obs = *static_cast<const LandmarkObservations*>(s.payload.get());
  json cylinders = json::array();
  for (const auto& o : obs.landmarks) {
    const double d = o.diameter_m > 0.0 ? o.diameter_m : 0.3;
    cylinders.push_back({{"pose", yaw_pose(o.x_m, o.y_m, 0.5, 0.0)},
                         {"size", {{"x", d}, {"y", d}, {"z", 1.0}}},
                         {"bottom_scale", 1.0},
                         {"top_scale", 1.0},
                         {"color", {{"r", 1.0}, {"g", 0.6}, {"b", 0.1}, {"a", 0.8}}}});
  }
  json entity{{"timestamp", timestamp(s.stamp)}, {"frame_id", s.frame.name()}, {"id", "landmarks"},
              {"lifetime", {{"sec", 0}, {"nsec", 0}}}, {"frame_locked", true}, {"metadata", json::array()},
              {"arrows", json::array()}, {"cubes", json::array()}, {"spheres", json::array()},
              {"cylinders", cylinders}, {"lines", json::array()}, {"triangles", json::array()},
              {"texts", json::array()}, {"models", json::array()}};
  return json{{"deletions", json::array()}, {"entities", json::array({entity})}};
}

std::optional<FoxgloveView> foxglove_view(const AnySample& first);

json vec3(double x, double y, double z) { return json{{"x", x}, {"y", y}, {"z", z}}; }

json frame_transform(TimeNs t, const std::string& parent, const std::string& child, const Vec3& translation,
                     const Quaternion& rotation) {
  return json{{"timestamp", timestamp(t)},
              {"parent_frame_id", parent},
              {"child_frame_id", child},
              {"translation", vec3(translation.x(), translation.y(), translation.z())},
              {"rotation", {{"x", rotation.x()}, {"y", rotation.y()}, {"z", rotation.z()}, {"w", rotation.w()}}}};
}

const json kFrameTransform = obj({{"timestamp", kTime},
                                  {"parent_frame_id", {{"type", "string"}}},
                                  {"child_frame_id", {{"type", "string"}}},
                                  {"translation", kVec3},
                                  {"rotation", kQuat}});

/// foxglove.FrameTransforms of a true pose: world -> base frame, plus the mounts when due.
FoxgloveView transforms_view(const FoxgloveOptions& options) {
  struct Schedule {
    bool sent = false;
    TimeNs last = 0;
  };
  auto schedule = std::make_shared<Schedule>();
  return FoxgloveView{
      std::string(kTransformsSuffix), "foxglove.FrameTransforms",
      titled("foxglove.FrameTransforms", {{"transforms", {{"type", "array"}, {"items", kFrameTransform}}}}),
      [options, schedule](const AnySample& s) {
        const auto& p = *static_cast<const Pose3DWithCovariance*>(s.payload.get());
        json transforms = json::array();
        const Quaternion q(p.orientation[0], p.orientation[1], p.orientation[2], p.orientation[3]);
        transforms.push_back(frame_transform(s.stamp, s.frame.name(), options.base_frame,
                                             Vec3(p.position[0], p.position[1], p.position[2]), q));
        if (!schedule->sent || s.stamp < schedule->last || s.stamp - schedule->last >= options.mount_period_ns) {
          schedule->sent = true;
          schedule->last = s.stamp;
          for (const auto& mount : options.mounts) {
            transforms.push_back(frame_transform(s.stamp, options.base_frame, mount.child_frame,
                                                 mount.T_base_sensor.translation(),
                                                 Quaternion(mount.T_base_sensor.rotation())));
          }
        }
        return json{{"transforms", transforms}};
      }};
}

/// foxglove.LocationFix of a GPS fix (none while there is no fix).
FoxgloveView location_view(const FoxgloveOptions& options, const std::string& sensor_frame) {
  const json schema = titled("foxglove.LocationFix", {{"timestamp", kTime},
                                                       {"frame_id", {{"type", "string"}}},
                                                       {"latitude", {{"type", "number"}}},
                                                       {"longitude", {{"type", "number"}}},
                                                       {"altitude", {{"type", "number"}}},
                                                       {"position_covariance", kNumbers},
                                                       {"position_covariance_type", {{"type", "integer"}}}});
  const GeodeticOrigin origin = options.origin;
  return FoxgloveView{std::string(kLocationSuffix), "foxglove.LocationFix", schema, [origin, sensor_frame](const AnySample& s) {
                        const auto& f = *static_cast<const GpsFix*>(s.payload.get());
                        if (f.status == GpsFix::Status::kNoFix) return json();
                        const GeodeticPosition g = to_geodetic(origin, f.position);
                        // The map frame is east-north-up, as LocationFix's covariance is.
                        bool any = false;
                        bool off_diagonal = false;
                        for (std::size_t i = 0; i < 9; ++i) {
                          any = any || f.covariance[i] != 0.0;
                          off_diagonal = off_diagonal || (i % 4 != 0 && f.covariance[i] != 0.0);
                        }
                        const int type = !any ? 0 : off_diagonal ? 3 : 2;  // UNKNOWN, KNOWN, DIAGONAL_KNOWN
                        return json{{"timestamp", timestamp(s.stamp)},
                                    {"frame_id", sensor_frame},
                                    {"latitude", g.latitude_deg},
                                    {"longitude", g.longitude_deg},
                                    {"altitude", g.altitude_m},
                                    {"position_covariance", f.covariance},
                                    {"position_covariance_type", type}};
                      }};
}

const json kBase64 = json{{"type", "string"}, {"contentEncoding", "base64"}};

/// foxglove.RawImage of a vtb.Image (the pixels as they are).
FoxgloveView raw_image_view() {
  return FoxgloveView{std::string(kViewSuffix), "foxglove.RawImage",
                      titled("foxglove.RawImage", {{"timestamp", kTime},
                                                   {"frame_id", {{"type", "string"}}},
                                                   {"width", {{"type", "integer"}}},
                                                   {"height", {{"type", "integer"}}},
                                                   {"encoding", {{"type", "string"}}},
                                                   {"step", {{"type", "integer"}}},
                                                   {"data", kBase64}}),
                      [](const AnySample& s) {
                        const auto& image = *static_cast<const Image*>(s.payload.get());
                        return json{{"timestamp", timestamp(s.stamp)}, {"frame_id", optical_frame(s.frame.name())},
                                    {"width", image.width},            {"height", image.height},
                                    {"encoding", image.encoding},      {"step", image.step},
                                    {"data", base64_encode(image.data)}};
                      }};
}

/// foxglove.CompressedImage of a mono8 / rgb8 vtb.Image, encoded by OpenCV.
FoxgloveView compressed_image_view(ImageViewFormat format, int jpeg_quality) {
  const std::string name = format == ImageViewFormat::kPng ? "png" : "jpeg";
  return FoxgloveView{
      std::string(kViewSuffix), "foxglove.CompressedImage",
      titled("foxglove.CompressedImage",
             {{"timestamp", kTime}, {"frame_id", {{"type", "string"}}}, {"data", kBase64}, {"format", {{"type", "string"}}}}),
      [name, jpeg_quality](const AnySample& s) {
        const auto& image = *static_cast<const Image*>(s.payload.get());
        const bool rgb = image.encoding == "rgb8";
        // OpenCV wants BGR; the wrapper does not copy, the conversion does.
        const cv::Mat pixels(static_cast<int>(image.height), static_cast<int>(image.width), rgb ? CV_8UC3 : CV_8UC1,
                             const_cast<std::uint8_t*>(image.data.data()), image.step);
        cv::Mat bgr;
        if (rgb) cv::cvtColor(pixels, bgr, cv::COLOR_RGB2BGR);
        std::vector<int> flags;
        if (name == "jpeg") flags = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
        std::vector<std::uint8_t> bytes;
        if (!cv::imencode(name == "png" ? ".png" : ".jpg", rgb ? bgr : pixels, bytes, flags)) {
          throw Error(fmt::format("OpenCV could not encode a {}x{} {} image as {}", image.width, image.height,
                                  image.encoding, name));
        }
        return json{{"timestamp", timestamp(s.stamp)},
                    {"frame_id", optical_frame(s.frame.name())},
                    {"data", base64_encode(bytes)},
                    {"format", name}};
      }};
}

}  // namespace

ImageViewFormat parse_image_view_format(const std::string& name) {
  if (name == "raw") return ImageViewFormat::kRaw;
  if (name == "png") return ImageViewFormat::kPng;
  if (name == "jpeg") return ImageViewFormat::kJpeg;
  throw InputError(fmt::format("unknown image view format '{}' (raw, png or jpeg)", name), std::nullopt,
                   suggestion_for(name, {"raw", "png", "jpeg"}));
}

std::string_view to_string(ImageViewFormat format) {
  switch (format) {
    case ImageViewFormat::kRaw: return "raw";
    case ImageViewFormat::kPng: return "png";
    case ImageViewFormat::kJpeg: return "jpeg";
  }
  return "raw";
}

std::string optical_frame(std::string_view sensor_frame) { return std::string(sensor_frame) + "_optical"; }

std::vector<FoxgloveView> foxglove_views(const AnySample& first, std::string_view component, OutputRole role,
                                         const FoxgloveOptions& options) {
  std::vector<FoxgloveView> views;
  if (auto view = foxglove_view(first)) views.push_back(std::move(*view));
  if (first.type == &payload_type<Pose3DWithCovariance>() && role == OutputRole::kGroundTruth) views.push_back(transforms_view(options));
  if (first.type == &payload_type<GpsFix>()) views.push_back(location_view(options, std::string(component)));
  if (first.type == &payload_type<Image>()) {
    const auto& image = *static_cast<const Image*>(first.payload.get());
    const bool compressible = image.encoding == "mono8" || image.encoding == "rgb8";
    if (options.images == ImageViewFormat::kRaw || !compressible) views.push_back(raw_image_view());
    else views.push_back(compressed_image_view(options.images, options.jpeg_quality));
  }
  return views;
}

namespace {

std::optional<FoxgloveView> foxglove_view(const AnySample& first) {
  const PayloadType& type = *first.type;
  const json pose_in_frame_schema = titled("foxglove.PoseInFrame", {{"timestamp", kTime}, {"frame_id", {{"type", "string"}}}, {"pose", kPose}});
  if (&type == &payload_type<LaserScan>()) {
    if (planar(*static_cast<const LaserScan*>(first.payload.get()))) {
      return FoxgloveView{std::string(kViewSuffix), "foxglove.LaserScan",
                          titled("foxglove.LaserScan", {{"timestamp", kTime},
                                                        {"frame_id", {{"type", "string"}}},
                                                        {"pose", kPose},
                                                        {"start_angle", {{"type", "number"}}},
                                                        {"end_angle", {{"type", "number"}}},
                                                        {"ranges", kNumbers},
                                                        {"intensities", kNumbers}}),
                          laser_scan_view};
    }
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PointCloud",
                        titled("foxglove.PointCloud", {{"timestamp", kTime},
                                                       {"frame_id", {{"type", "string"}}},
                                                       {"pose", kPose},
                                                       {"point_stride", {{"type", "integer"}}},
                                                       {"fields", {{"type", "array"}}},
                                                       {"data", {{"type", "string"}, {"contentEncoding", "base64"}}}}),
                        point_cloud_view};
  }
  if (&type == &payload_type<Pose3DWithCovariance>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& p = *static_cast<const Pose3DWithCovariance*>(s.payload.get());
                          return pose_in_frame(s.stamp, "world",
                                               json{{"position", {{"x", p.position[0]}, {"y", p.position[1]}, {"z", p.position[2]}}},
                                                    {"orientation", {{"x", p.orientation[1]}, {"y", p.orientation[2]},
                                                                     {"z", p.orientation[3]}, {"w", p.orientation[0]}}}});
                        }};
  }
  if (&type == &payload_type<Pose2DWithCovariance>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& p = *static_cast<const Pose2DWithCovariance*>(s.payload.get());
                          return pose_in_frame(s.stamp, "map", yaw_pose(p.pose.x, p.pose.y, 0.0, p.pose.theta));
                        }};
  }
  if (&type == &payload_type<Odometry>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& o = *static_cast<const Odometry*>(s.payload.get());
                          return pose_in_frame(s.stamp, "odom", yaw_pose(o.pose.x, o.pose.y, 0.0, o.pose.theta));
                        }};
  }
  if (&type == &payload_type<GpsFix>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& f = *static_cast<const GpsFix*>(s.payload.get());
                          return pose_in_frame(s.stamp, "map",
                                               yaw_pose(f.position[0], f.position[1], f.position[2],
                                                        f.has_heading ? f.heading_rad : 0.0));
                        }};
  }
  if (&type == &payload_type<LandmarkObservations>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.SceneUpdate",
                        titled("foxglove.SceneUpdate", {{"deletions", {{"type", "array"}}}, {"entities", {{"type", "array"}}}}),
                        landmarks_view};
  }
  return std::nullopt;
}

}  // namespace

}  // namespace vtb::record
