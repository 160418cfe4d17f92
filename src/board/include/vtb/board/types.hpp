#pragma once
// Built-in payload types: scalar, 3-vector, 2D and 3D pose with covariance, event.

#include <array>
#include <string>

#include "vtb/board/payload.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb {

struct Scalar {
  double value = 0.0;
  friend bool operator==(const Scalar&, const Scalar&) = default;
};

struct Vector3 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  friend bool operator==(const Vector3&, const Vector3&) = default;
};

/// A planar pose with its 3x3 covariance over (x, y, theta), row-major.
struct Pose2DWithCovariance {
  Pose2 pose;
  std::array<double, 9> covariance{};
  friend bool operator==(const Pose2DWithCovariance&, const Pose2DWithCovariance&) = default;
};

/// A 3D pose (position, orientation quaternion w,x,y,z) with 6x6 covariance over
/// (x, y, z, roll, pitch, yaw), row-major.
struct Pose3DWithCovariance {
  std::array<double, 3> position{};
  std::array<double, 4> orientation{1.0, 0.0, 0.0, 0.0};
  std::array<double, 36> covariance{};
  friend bool operator==(const Pose3DWithCovariance&, const Pose3DWithCovariance&) = default;
};

/// Something that happened: a parameter change, a mode switch, a message.
struct Event {
  std::string kind;  ///< machine-readable category ("param_change", "mode", ...)
  std::string text;  ///< human-readable description
  nlohmann::json data = nlohmann::json::object();  ///< structured details
  friend bool operator==(const Event&, const Event&) = default;
};

template <>
struct PayloadTraits<Scalar> {
  static constexpr std::string_view name = "vtb.Scalar";
  static nlohmann::json to_json(const Scalar& v);
  static Scalar from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

template <>
struct PayloadTraits<Vector3> {
  static constexpr std::string_view name = "vtb.Vector3";
  static nlohmann::json to_json(const Vector3& v);
  static Vector3 from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

template <>
struct PayloadTraits<Pose2DWithCovariance> {
  static constexpr std::string_view name = "vtb.Pose2DWithCovariance";
  static nlohmann::json to_json(const Pose2DWithCovariance& v);
  static Pose2DWithCovariance from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

template <>
struct PayloadTraits<Pose3DWithCovariance> {
  static constexpr std::string_view name = "vtb.Pose3DWithCovariance";
  static nlohmann::json to_json(const Pose3DWithCovariance& v);
  static Pose3DWithCovariance from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

template <>
struct PayloadTraits<Event> {
  static constexpr std::string_view name = "vtb.Event";
  static nlohmann::json to_json(const Event& v);
  static Event from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

namespace json_schema {
/// Helpers for writing payload schemas compactly.
nlohmann::json object(nlohmann::json properties, std::vector<std::string> required, std::string title);
nlohmann::json number(std::string description = {});
nlohmann::json integer(std::string description = {});
nlohmann::json string(std::string description = {});
nlohmann::json number_array(std::size_t size, std::string description = {});
}  // namespace json_schema

/// Reads a required member of a JSON object; throws InputError naming the member.
const nlohmann::json& json_member(const nlohmann::json& j, std::string_view key);
double json_number(const nlohmann::json& j, std::string_view key);

}  // namespace vtb
