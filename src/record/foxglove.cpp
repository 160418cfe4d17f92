#include "vtb/record/foxglove.hpp"

#include <cmath>
#include <cstring>

#include "vtb/board/types.hpp"
#include "vtb/core/base64.hpp"
#include "vtb/perception/landmarks.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::record {

using nlohmann::json;

namespace {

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

}  // namespace

std::optional<FoxgloveView> foxglove_view(const AnySample& first) {
  const PayloadType& type = *first.type;
  const json pose_in_frame_schema = titled("foxglove.PoseInFrame", {{"timestamp", kTime}, {"frame_id", {{"type", "string"}}}, {"pose", kPose}});
  if (&type == &payload_type<LaserScan>()) {
    if (planar(*static_cast<const LaserScan*>(first.payload.get()))) {
      return FoxgloveView{"foxglove.LaserScan",
                          titled("foxglove.LaserScan", {{"timestamp", kTime},
                                                        {"frame_id", {{"type", "string"}}},
                                                        {"pose", kPose},
                                                        {"start_angle", {{"type", "number"}}},
                                                        {"end_angle", {{"type", "number"}}},
                                                        {"ranges", kNumbers},
                                                        {"intensities", kNumbers}}),
                          laser_scan_view};
    }
    return FoxgloveView{"foxglove.PointCloud",
                        titled("foxglove.PointCloud", {{"timestamp", kTime},
                                                       {"frame_id", {{"type", "string"}}},
                                                       {"pose", kPose},
                                                       {"point_stride", {{"type", "integer"}}},
                                                       {"fields", {{"type", "array"}}},
                                                       {"data", {{"type", "string"}, {"contentEncoding", "base64"}}}}),
                        point_cloud_view};
  }
  if (&type == &payload_type<Pose3DWithCovariance>()) {
    return FoxgloveView{"foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& p = *static_cast<const Pose3DWithCovariance*>(s.payload.get());
                          return pose_in_frame(s.stamp, "world",
                                               json{{"position", {{"x", p.position[0]}, {"y", p.position[1]}, {"z", p.position[2]}}},
                                                    {"orientation", {{"x", p.orientation[1]}, {"y", p.orientation[2]},
                                                                     {"z", p.orientation[3]}, {"w", p.orientation[0]}}}});
                        }};
  }
  if (&type == &payload_type<Pose2DWithCovariance>()) {
    return FoxgloveView{"foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& p = *static_cast<const Pose2DWithCovariance*>(s.payload.get());
                          return pose_in_frame(s.stamp, "map", yaw_pose(p.pose.x, p.pose.y, 0.0, p.pose.theta));
                        }};
  }
  if (&type == &payload_type<Odometry>()) {
    return FoxgloveView{"foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& o = *static_cast<const Odometry*>(s.payload.get());
                          return pose_in_frame(s.stamp, "odom", yaw_pose(o.pose.x, o.pose.y, 0.0, o.pose.theta));
                        }};
  }
  if (&type == &payload_type<GpsFix>()) {
    return FoxgloveView{"foxglove.PoseInFrame", pose_in_frame_schema, [](const AnySample& s) {
                          const auto& f = *static_cast<const GpsFix*>(s.payload.get());
                          return pose_in_frame(s.stamp, "map",
                                               yaw_pose(f.position[0], f.position[1], f.position[2],
                                                        f.has_heading ? f.heading_rad : 0.0));
                        }};
  }
  if (&type == &payload_type<LandmarkObservations>()) {
    return FoxgloveView{"foxglove.SceneUpdate",
                        titled("foxglove.SceneUpdate", {{"deletions", {{"type", "array"}}}, {"entities", {{"type", "array"}}}}),
                        landmarks_view};
  }
  return std::nullopt;
}

}  // namespace vtb::record
