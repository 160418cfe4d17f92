#include "vtb/board/types.hpp"

#include <fmt/format.h>

#include "vtb/core/error.hpp"

namespace vtb {

using nlohmann::json;

const json& json_member(const json& j, std::string_view key) {
  if (!j.is_object()) throw InputError(fmt::format("expected a JSON object with '{}', got {}", key, j.type_name()));
  auto it = j.find(key);
  if (it == j.end()) throw InputError(fmt::format("JSON object lacks '{}'", key));
  return *it;
}

double json_number(const json& j, std::string_view key) {
  const json& v = json_member(j, key);
  if (!v.is_number()) throw InputError(fmt::format("'{}' must be a number, got {}", key, v.type_name()));
  return v.get<double>();
}

namespace {
template <std::size_t N>
std::array<double, N> number_array(const json& j, std::string_view key) {
  const json& v = json_member(j, key);
  if (!v.is_array() || v.size() != N) throw InputError(fmt::format("'{}' must be an array of {} numbers", key, N));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!v[i].is_number()) throw InputError(fmt::format("'{}'[{}] must be a number", key, i));
    out[i] = v[i].get<double>();
  }
  return out;
}
}  // namespace

namespace json_schema {
json object(json properties, std::vector<std::string> required, std::string title) {
  return json{{"$schema", "https://json-schema.org/draft/2020-12/schema"},
              {"title", std::move(title)},
              {"type", "object"},
              {"properties", std::move(properties)},
              {"required", std::move(required)}};
}
json number(std::string description) { return json{{"type", "number"}, {"description", std::move(description)}}; }
json integer(std::string description) { return json{{"type", "integer"}, {"description", std::move(description)}}; }
json string(std::string description) { return json{{"type", "string"}, {"description", std::move(description)}}; }
json number_array(std::size_t size, std::string description) {
  return json{{"type", "array"},
              {"items", {{"type", "number"}}},
              {"minItems", size},
              {"maxItems", size},
              {"description", std::move(description)}};
}
}  // namespace json_schema

json PayloadTraits<Scalar>::to_json(const Scalar& v) { return json{{"value", v.value}}; }
Scalar PayloadTraits<Scalar>::from_json(const json& j) { return Scalar{json_number(j, "value")}; }
json PayloadTraits<Scalar>::schema() {
  return json_schema::object({{"value", json_schema::number("the value")}}, {"value"}, "vtb.Scalar");
}

json PayloadTraits<Vector3>::to_json(const Vector3& v) { return json{{"x", v.x}, {"y", v.y}, {"z", v.z}}; }
Vector3 PayloadTraits<Vector3>::from_json(const json& j) {
  return Vector3{json_number(j, "x"), json_number(j, "y"), json_number(j, "z")};
}
json PayloadTraits<Vector3>::schema() {
  return json_schema::object({{"x", json_schema::number()}, {"y", json_schema::number()}, {"z", json_schema::number()}},
                             {"x", "y", "z"}, "vtb.Vector3");
}

json PayloadTraits<Pose2DWithCovariance>::to_json(const Pose2DWithCovariance& v) {
  return json{{"x", v.pose.x}, {"y", v.pose.y}, {"theta", v.pose.theta}, {"covariance", v.covariance}};
}
Pose2DWithCovariance PayloadTraits<Pose2DWithCovariance>::from_json(const json& j) {
  return Pose2DWithCovariance{Pose2{json_number(j, "x"), json_number(j, "y"), json_number(j, "theta")},
                              number_array<9>(j, "covariance")};
}
json PayloadTraits<Pose2DWithCovariance>::schema() {
  return json_schema::object({{"x", json_schema::number("m")},
                              {"y", json_schema::number("m")},
                              {"theta", json_schema::number("heading, rad")},
                              {"covariance", json_schema::number_array(9, "3x3 row-major over x, y, theta")}},
                             {"x", "y", "theta", "covariance"}, "vtb.Pose2DWithCovariance");
}

json PayloadTraits<Pose3DWithCovariance>::to_json(const Pose3DWithCovariance& v) {
  return json{{"position", v.position}, {"orientation", v.orientation}, {"covariance", v.covariance}};
}
Pose3DWithCovariance PayloadTraits<Pose3DWithCovariance>::from_json(const json& j) {
  return Pose3DWithCovariance{number_array<3>(j, "position"), number_array<4>(j, "orientation"),
                              number_array<36>(j, "covariance")};
}
json PayloadTraits<Pose3DWithCovariance>::schema() {
  return json_schema::object(
      {{"position", json_schema::number_array(3, "x, y, z in m")},
       {"orientation", json_schema::number_array(4, "quaternion w, x, y, z")},
       {"covariance", json_schema::number_array(36, "6x6 row-major over x, y, z, roll, pitch, yaw")}},
      {"position", "orientation", "covariance"}, "vtb.Pose3DWithCovariance");
}

json PayloadTraits<Event>::to_json(const Event& v) { return json{{"kind", v.kind}, {"text", v.text}, {"data", v.data}}; }
Event PayloadTraits<Event>::from_json(const json& j) {
  const json& kind = json_member(j, "kind");
  const json& text = json_member(j, "text");
  if (!kind.is_string() || !text.is_string()) throw InputError("Event 'kind' and 'text' must be strings");
  return Event{kind.get<std::string>(), text.get<std::string>(), j.value("data", json::object())};
}
json PayloadTraits<Event>::schema() {
  return json_schema::object({{"kind", json_schema::string("category")},
                              {"text", json_schema::string("description")},
                              {"data", json{{"type", "object"}}}},
                             {"kind", "text"}, "vtb.Event");
}

}  // namespace vtb
