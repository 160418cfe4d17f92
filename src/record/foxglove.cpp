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
#include "vtb/sensors/filter_statistics.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

using nlohmann::json;

namespace {

constexpr std::string_view kViewSuffix = "/foxglove";
constexpr std::string_view kTransformsSuffix = "/foxglove/transforms";
constexpr std::string_view kLocationSuffix = "/foxglove/location";
constexpr std::string_view kCalibrationSuffix = "/foxglove/calibration";
constexpr std::string_view kAmplitudeSuffix = "/foxglove/amplitude";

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

// The places the Visual GPS's belief holds (map frame): one arrow per mode, its length growing
// with the mode's mass, and a label with the mass and the filter's state; nothing drawn (an empty
// scene) before the first mode.
json modes_view(const AnySample& s) {
  const auto& st = *static_cast<const FilterStatistics*>(s.payload.get());
  json arrows = json::array(), texts = json::array();
  for (std::size_t k = 0; k < st.modes.size(); ++k) {
    const auto& m = st.modes[k];
    const bool first = k == 0;
    const json color = first && st.state == "converged" ? json{{"r", 0.1}, {"g", 0.8}, {"b", 0.2}, {"a", 0.9}}
                                                         : json{{"r", 1.0}, {"g", 0.7}, {"b", 0.0}, {"a", 0.9}};
    arrows.push_back({{"pose", yaw_pose(m.x_m, m.y_m, 1.0, m.heading_rad)},
                      {"shaft_length", 1.0 + 4.0 * m.mass},
                      {"shaft_diameter", 0.2},
                      {"head_length", 0.6},
                      {"head_diameter", 0.5},
                      {"color", color}});
    texts.push_back({{"pose", yaw_pose(m.x_m, m.y_m, 2.0, 0.0)},
                     {"billboard", true},
                     {"font_size", 14.0},
                     {"scale_invariant", true},
                     {"color", color},
                     {"text", fmt::format("{}{:.0f} %", first ? st.state + " " : std::string(), 100.0 * m.mass)}});
  }
  json entity{{"timestamp", timestamp(s.stamp)}, {"frame_id", "map"}, {"id", "modes"},
              {"lifetime", {{"sec", 0}, {"nsec", 0}}}, {"frame_locked", false}, {"metadata", json::array()},
              {"arrows", arrows}, {"cubes", json::array()}, {"spheres", json::array()},
              {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
              {"texts", texts}, {"models", json::array()}};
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

const json kFrameTransformsSchema =
    titled("foxglove.FrameTransforms", {{"transforms", {{"type", "array"}, {"items", kFrameTransform}}}});

json frame_transform(TimeNs t, const std::string& parent, const std::string& child, const Isometry3& T) {
  return frame_transform(t, parent, child, T.translation(), Quaternion(T.rotation()));
}

/// The pose a sample carries (the child in the sample's frame), as it is in the payload: its
/// quaternion, or the yaw's for planar poses; nullopt for payload types without a pose.
struct CarriedPose {
  Vec3 translation;
  Quaternion rotation;
};
std::optional<CarriedPose> pose_of(const AnySample& s) {
  auto planar = [](const Pose2& p) {
    return CarriedPose{Vec3(p.x, p.y, 0.0), Quaternion(std::cos(p.theta / 2), 0.0, 0.0, std::sin(p.theta / 2))};
  };
  if (s.type == &payload_type<Pose3DWithCovariance>()) {
    const auto& p = *static_cast<const Pose3DWithCovariance*>(s.payload.get());
    return CarriedPose{Vec3(p.position[0], p.position[1], p.position[2]),
                       Quaternion(p.orientation[0], p.orientation[1], p.orientation[2], p.orientation[3])};
  }
  if (s.type == &payload_type<Pose2DWithCovariance>()) return planar(static_cast<const Pose2DWithCovariance*>(s.payload.get())->pose);
  if (s.type == &payload_type<Odometry>()) return planar(static_cast<const Odometry*>(s.payload.get())->pose);
  return std::nullopt;
}

/// foxglove.FrameTransforms of the moving links a topic's samples carry. A link whose parent is
/// not the samples' frame F gets the fixed T_parent_F in front (looked up at the first sample).
FoxgloveView transforms_view(const AnySample& first, const TopicFrames& frames) {
  struct Link {
    std::string parent;
    std::string child;
    std::optional<Isometry3> T_parent_frame;  // nullopt: the parent is the sample's frame
  };
  std::vector<Link> links;
  const std::string& frame = first.frame.name();
  for (const auto& m : frames.moving) {
    Link l{m.parent.empty() ? frame : m.parent, m.child, std::nullopt};
    if (l.parent != frame && frames.fixed != nullptr && frames.fixed->contains(l.parent) && frames.fixed->contains(frame)) {
      try {
        l.T_parent_frame = frames.fixed->lookup(l.parent, frame);
      } catch (const InputError&) {
        // Unconnected fixed parts: the samples' frame is taken as the parent itself.
      }
    }
    links.push_back(std::move(l));
  }
  return FoxgloveView{std::string(kTransformsSuffix), "foxglove.FrameTransforms", kFrameTransformsSchema,
                      [links](const AnySample& s) {
                        const auto pose = pose_of(s);
                        if (!pose) return json();
                        json transforms = json::array();
                        for (const auto& l : links) {
                          if (!l.T_parent_frame) {
                            transforms.push_back(frame_transform(s.stamp, l.parent, l.child, pose->translation, pose->rotation));
                            continue;
                          }
                          Isometry3 T_frame_child = Isometry3::Identity();
                          T_frame_child.linear() = pose->rotation.normalized().toRotationMatrix();
                          T_frame_child.translation() = pose->translation;
                          transforms.push_back(frame_transform(s.stamp, l.parent, l.child, *l.T_parent_frame * T_frame_child));
                        }
                        return json{{"transforms", transforms}};
                      }};
}

/// foxglove.LocationFix of a GPS fix (none while there is no fix).
FoxgloveView location_view(const FoxgloveOptions& options, const std::string& antenna_frame) {
  const json schema = titled("foxglove.LocationFix", {{"timestamp", kTime},
                                                       {"frame_id", {{"type", "string"}}},
                                                       {"latitude", {{"type", "number"}}},
                                                       {"longitude", {{"type", "number"}}},
                                                       {"altitude", {{"type", "number"}}},
                                                       {"position_covariance", kNumbers},
                                                       {"position_covariance_type", {{"type", "integer"}}}});
  const GeodeticOrigin origin = options.origin;
  return FoxgloveView{std::string(kLocationSuffix), "foxglove.LocationFix", schema, [origin, antenna_frame](const AnySample& s) {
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
                                    {"frame_id", antenna_frame},
                                    {"latitude", g.latitude_deg},
                                    {"longitude", g.longitude_deg},
                                    {"altitude", g.altitude_m},
                                    {"position_covariance", f.covariance},
                                    {"position_covariance_type", type}};
                      }};
}

const json kBase64 = json{{"type", "string"}, {"contentEncoding", "base64"}};

/// The image a view shows of a sample: the sample's vtb.Image, or one of a vtb.TofFrame's.
using ImageOf = const Image& (*)(const AnySample&);
const Image& the_image(const AnySample& s) { return *static_cast<const Image*>(s.payload.get()); }
const Image& tof_distance(const AnySample& s) { return static_cast<const TofFrame*>(s.payload.get())->distance; }
const Image& tof_amplitude(const AnySample& s) { return static_cast<const TofFrame*>(s.payload.get())->amplitude; }

/// foxglove.RawImage of an image (the pixels as they are).
FoxgloveView raw_image_view(std::string suffix = std::string(kViewSuffix), ImageOf image_of = the_image) {
  return FoxgloveView{std::move(suffix), "foxglove.RawImage",
                      titled("foxglove.RawImage", {{"timestamp", kTime},
                                                   {"frame_id", {{"type", "string"}}},
                                                   {"width", {{"type", "integer"}}},
                                                   {"height", {{"type", "integer"}}},
                                                   {"encoding", {{"type", "string"}}},
                                                   {"step", {{"type", "integer"}}},
                                                   {"data", kBase64}}),
                      [image_of](const AnySample& s) {
                        const Image& image = image_of(s);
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
        // OpenCV wants BGR; the view does not copy, the conversion does.
        const cv::Mat pixels = image_view(image);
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

/// foxglove.CameraCalibration of an image's pinhole: "plumb_bob" with the image's distortion
/// coefficients (zero for an ideal pinhole), K from its intrinsics, R = I, P = [K | 0].
FoxgloveView calibration_view(ImageOf image_of = the_image) {
  return FoxgloveView{
      std::string(kCalibrationSuffix), "foxglove.CameraCalibration",
      titled("foxglove.CameraCalibration", {{"timestamp", kTime},
                                            {"frame_id", {{"type", "string"}}},
                                            {"width", {{"type", "integer"}}},
                                            {"height", {{"type", "integer"}}},
                                            {"distortion_model", {{"type", "string"}}},
                                            {"D", kNumbers},
                                            {"K", kNumbers},
                                            {"R", kNumbers},
                                            {"P", kNumbers}}),
      [image_of](const AnySample& s) {
        const Image& image = image_of(s);
        const double fx = image.fx_px, fy = image.fy_px, cx = image.cx_px, cy = image.cy_px;
        return json{{"timestamp", timestamp(s.stamp)},
                    {"frame_id", optical_frame(s.frame.name())},
                    {"width", image.width},
                    {"height", image.height},
                    {"distortion_model", "plumb_bob"},
                    {"D", image.distortion.empty() ? std::vector<double>(5, 0.0) : image.distortion},
                    {"K", {fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0}},
                    {"R", {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}},
                    {"P", {fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0}}};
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

std::vector<FoxgloveView> foxglove_views(const AnySample& first, const TopicFrames& frames,
                                         const FoxgloveOptions& options) {
  std::vector<FoxgloveView> views;
  if (auto view = foxglove_view(first)) views.push_back(std::move(*view));
  if (!frames.moving.empty() && pose_of(first)) views.push_back(transforms_view(first, frames));
  if (first.type == &payload_type<GpsFix>()) views.push_back(location_view(options, frames.location_frame));
  if (first.type == &payload_type<Image>()) {
    const auto& image = *static_cast<const Image*>(first.payload.get());
    const bool compressible = image.encoding == "mono8" || image.encoding == "rgb8";
    if (options.images == ImageViewFormat::kRaw || !compressible) views.push_back(raw_image_view());
    else views.push_back(compressed_image_view(options.images, options.jpeg_quality));
    views.push_back(calibration_view());
  }
  if (first.type == &payload_type<TofFrame>()) {
    views.push_back(raw_image_view(std::string(kViewSuffix), tof_distance));
    views.push_back(raw_image_view(std::string(kAmplitudeSuffix), tof_amplitude));
    views.push_back(calibration_view(tof_distance));
  }
  return views;
}

FixedTransforms::FixedTransforms(const FrameTree& tree, TimeNs period_ns) : links_(tree.links()), period_ns_(period_ns) {}

json FixedTransforms::schema() { return kFrameTransformsSchema; }

json FixedTransforms::due(TimeNs stamp) {
  if (links_.empty() || (sent_ && stamp >= last_ && stamp - last_ < period_ns_)) return json();
  sent_ = true;
  last_ = stamp;
  json transforms = json::array();
  for (const auto& l : links_) transforms.push_back(frame_transform(stamp, l.parent, l.child, l.T_parent_child));
  return json{{"transforms", transforms}};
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
                          return pose_in_frame(s.stamp, s.frame.name(),
                                               json{{"position", {{"x", p.position[0]}, {"y", p.position[1]}, {"z", p.position[2]}}},
                                                    {"orientation", {{"x", p.orientation[1]}, {"y", p.orientation[2]},
                                                                     {"z", p.orientation[3]}, {"w", p.orientation[0]}}}});
                        }};
  }
  if (&type == &payload_type<Pose2DWithCovariance>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& p = *static_cast<const Pose2DWithCovariance*>(s.payload.get());
                          return pose_in_frame(s.stamp, s.frame.name(), yaw_pose(p.pose.x, p.pose.y, 0.0, p.pose.theta));
                        }};
  }
  if (&type == &payload_type<Odometry>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& o = *static_cast<const Odometry*>(s.payload.get());
                          return pose_in_frame(s.stamp, s.frame.name(), yaw_pose(o.pose.x, o.pose.y, 0.0, o.pose.theta));
                        }};
  }
  if (&type == &payload_type<GpsFix>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& f = *static_cast<const GpsFix*>(s.payload.get());
                          return pose_in_frame(s.stamp, s.frame.name(),
                                               yaw_pose(f.position[0], f.position[1], f.position[2],
                                                        f.has_heading ? f.heading_rad : 0.0));
                        }};
  }
  if (&type == &payload_type<FilterStatistics>()) {
    return FoxgloveView{std::string(kViewSuffix), "foxglove.SceneUpdate",
                        titled("foxglove.SceneUpdate", {{"deletions", {{"type", "array"}}}, {"entities", {{"type", "array"}}}}),
                        modes_view};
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
