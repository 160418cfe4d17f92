#include "vtb/sensors/types.hpp"

#include <fmt/format.h>

#include <cstring>

#include "vtb/board/registry.hpp"
#include "vtb/board/types.hpp"
#include "vtb/sensors/filter_statistics.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/core/base64.hpp"
#include "vtb/core/error.hpp"
#include "vtb/sensors/sim/pose_sensors.hpp"

namespace vtb {

using nlohmann::json;

std::string_view to_string(HitClass c) {
  switch (c) {
    case HitClass::kNone: return "none";
    case HitClass::kGround: return "ground";
    case HitClass::kRock: return "rock";
    case HitClass::kTree: return "tree";
    case HitClass::kClutter: return "clutter";
    case HitClass::kOther: return "other";
  }
  return "other";
}

HitClass parse_hit_class(std::string_view name) {
  for (auto c : {HitClass::kNone, HitClass::kGround, HitClass::kRock, HitClass::kTree, HitClass::kClutter,
                 HitClass::kOther}) {
    if (to_string(c) == name) return c;
  }
  throw InputError(fmt::format("unknown hit class '{}' (known: none, ground, rock, tree, clutter, other)", name));
}

void LaserScan::resize(std::size_t n) {
  azimuth_rad.resize(n, 0.0F);
  elevation_rad.resize(n, 0.0F);
  range_m.resize(n, kNoReturn);
  reflectivity.resize(n, 0.0F);
  incidence_rad.resize(n, 0.0F);
  object_id.resize(n, 0);
  hit_class.resize(n, HitClass::kNone);
}

Vec3 LaserScan::point(std::size_t i) const {
  const double r = range_m[i];
  const double ce = std::cos(static_cast<double>(elevation_rad[i]));
  return {r * ce * std::cos(static_cast<double>(azimuth_rad[i])), r * ce * std::sin(static_cast<double>(azimuth_rad[i])),
          r * std::sin(static_cast<double>(elevation_rad[i]))};
}

bool LaserScan::consistent() const {
  const std::size_t n = range_m.size();
  return azimuth_rad.size() == n && elevation_rad.size() == n && reflectivity.size() == n &&
         incidence_rad.size() == n && object_id.size() == n && hit_class.size() == n;
}

namespace {

json float_array(const std::vector<float>& v) {
  json a = json::array();
  for (float x : v) {
    if (std::isfinite(x)) a.push_back(x);
    else a.push_back(nullptr);  // JSON has no infinity: null means "no return"
  }
  return a;
}

std::vector<float> read_float_array(const json& j, std::string_view key, std::size_t n, float null_value) {
  const json& a = json_member(j, key);
  if (!a.is_array() || a.size() != n) throw InputError(fmt::format("LaserScan '{}' must be an array of {} numbers", key, n));
  std::vector<float> v;
  v.reserve(n);
  for (const auto& x : a) {
    if (x.is_null()) v.push_back(null_value);
    else if (x.is_number()) v.push_back(x.get<float>());
    else throw InputError(fmt::format("LaserScan '{}' holds a non-number", key));
  }
  return v;
}

template <std::size_t N>
std::array<double, N> read_array(const json& j, std::string_view key) {
  const json& a = json_member(j, key);
  if (!a.is_array() || a.size() != N) throw InputError(fmt::format("'{}' must be an array of {} numbers", key, N));
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    if (!a[i].is_number()) throw InputError(fmt::format("'{}'[{}] must be a number", key, i));
    out[i] = a[i].get<double>();
  }
  return out;
}

json float_array_schema(std::string description) {
  return json{{"type", "array"}, {"items", {{"type", {"number", "null"}}}}, {"description", std::move(description)}};
}

}  // namespace

json PayloadTraits<LaserScan>::to_json(const LaserScan& v) {
  json ids = json::array();
  for (auto id : v.object_id) ids.push_back(id);
  json classes = json::array();
  for (auto c : v.hit_class) classes.push_back(static_cast<int>(c));
  return json{{"range_min_m", v.range_min_m},   {"range_max_m", v.range_max_m},
              {"azimuth_rad", float_array(v.azimuth_rad)}, {"elevation_rad", float_array(v.elevation_rad)},
              {"range_m", float_array(v.range_m)}, {"reflectivity", float_array(v.reflectivity)},
              {"incidence_rad", float_array(v.incidence_rad)}, {"object_id", ids}, {"hit_class", classes}};
}

LaserScan PayloadTraits<LaserScan>::from_json(const json& j) {
  LaserScan s;
  s.range_min_m = static_cast<float>(json_number(j, "range_min_m"));
  s.range_max_m = static_cast<float>(json_number(j, "range_max_m"));
  const json& ranges = json_member(j, "range_m");
  if (!ranges.is_array()) throw InputError("LaserScan 'range_m' must be an array");
  const std::size_t n = ranges.size();
  s.range_m = read_float_array(j, "range_m", n, LaserScan::kNoReturn);
  s.azimuth_rad = read_float_array(j, "azimuth_rad", n, 0.0F);
  s.elevation_rad = read_float_array(j, "elevation_rad", n, 0.0F);
  s.reflectivity = read_float_array(j, "reflectivity", n, 0.0F);
  s.incidence_rad = read_float_array(j, "incidence_rad", n, 0.0F);
  const json& ids = json_member(j, "object_id");
  const json& classes = json_member(j, "hit_class");
  if (!ids.is_array() || ids.size() != n || !classes.is_array() || classes.size() != n) {
    throw InputError(fmt::format("LaserScan 'object_id' and 'hit_class' must have {} entries", n));
  }
  for (const auto& id : ids) {
    if (!id.is_number_unsigned()) throw InputError("LaserScan 'object_id' entries must be unsigned integers");
    s.object_id.push_back(id.get<std::uint32_t>());
  }
  for (const auto& c : classes) {
    if (!c.is_number_integer() || c.get<int>() < 0 || c.get<int>() > static_cast<int>(HitClass::kOther)) {
      throw InputError("LaserScan 'hit_class' entries must be integers 0..5");
    }
    s.hit_class.push_back(static_cast<HitClass>(c.get<int>()));
  }
  return s;
}

json PayloadTraits<LaserScan>::schema() {
  return json_schema::object(
      {{"range_min_m", json_schema::number("m")},
       {"range_max_m", json_schema::number("m")},
       {"azimuth_rad", float_array_schema("beam azimuth in the sensor frame, counter-clockwise from x")},
       {"elevation_rad", float_array_schema("beam elevation above the sensor's x-y plane")},
       {"range_m", float_array_schema("range per beam; null = no return")},
       {"reflectivity", float_array_schema("surface reflectivity 0..1")},
       {"incidence_rad", float_array_schema("angle between beam and surface normal")},
       {"object_id", json{{"type", "array"}, {"items", {{"type", "integer"}}}}},
       {"hit_class", json{{"type", "array"},
                          {"items", {{"type", "integer"}}},
                          {"description", "0 none, 1 ground, 2 rock, 3 tree, 4 clutter, 5 other"}}}},
      {"range_min_m", "range_max_m", "azimuth_rad", "elevation_rad", "range_m", "reflectivity", "incidence_rad",
       "object_id", "hit_class"},
      "vtb.LaserScan");
}

json PayloadTraits<Odometry>::to_json(const Odometry& v) {
  return json{{"linear_velocity_mps", v.linear_velocity_mps},
              {"angular_velocity_radps", v.angular_velocity_radps},
              {"x", v.pose.x},
              {"y", v.pose.y},
              {"theta", v.pose.theta},
              {"distance_m", v.distance_m}};
}
Odometry PayloadTraits<Odometry>::from_json(const json& j) {
  return Odometry{json_number(j, "linear_velocity_mps"), json_number(j, "angular_velocity_radps"),
                  Pose2{json_number(j, "x"), json_number(j, "y"), json_number(j, "theta")}, json_number(j, "distance_m")};
}
json PayloadTraits<Odometry>::schema() {
  return json_schema::object({{"linear_velocity_mps", json_schema::number("forward speed, m/s")},
                              {"angular_velocity_radps", json_schema::number("yaw rate, rad/s")},
                              {"x", json_schema::number("dead-reckoned x, m (odometry frame)")},
                              {"y", json_schema::number("dead-reckoned y, m")},
                              {"theta", json_schema::number("dead-reckoned heading, rad")},
                              {"distance_m", json_schema::number("path length so far, m")}},
                             {"linear_velocity_mps", "angular_velocity_radps", "x", "y", "theta", "distance_m"},
                             "vtb.Odometry");
}

json PayloadTraits<ImuSample>::to_json(const ImuSample& v) {
  return json{{"angular_velocity_radps", v.angular_velocity_radps}, {"specific_force_mps2", v.specific_force_mps2}};
}
ImuSample PayloadTraits<ImuSample>::from_json(const json& j) {
  return ImuSample{read_array<3>(j, "angular_velocity_radps"), read_array<3>(j, "specific_force_mps2")};
}
json PayloadTraits<ImuSample>::schema() {
  return json_schema::object({{"angular_velocity_radps", json_schema::number_array(3, "gyro x, y, z in rad/s")},
                              {"specific_force_mps2", json_schema::number_array(3, "accelerometer x, y, z in m/s²")}},
                             {"angular_velocity_radps", "specific_force_mps2"}, "vtb.Imu");
}

json PayloadTraits<GpsFix>::to_json(const GpsFix& v) {
  return json{{"status", static_cast<int>(v.status)}, {"position", v.position},
              {"covariance", v.covariance},           {"has_heading", v.has_heading},
              {"heading_rad", v.heading_rad},         {"heading_variance_rad2", v.heading_variance_rad2}};
}
GpsFix PayloadTraits<GpsFix>::from_json(const json& j) {
  GpsFix f;
  const json& status = json_member(j, "status");
  if (!status.is_number_integer() || status.get<int>() < 0 || status.get<int>() > 3) {
    throw InputError("GpsFix 'status' must be 0 (no fix), 1 (fix), 2 (differential) or 3 (estimate)");
  }
  f.status = static_cast<GpsFix::Status>(status.get<int>());
  f.position = read_array<3>(j, "position");
  f.covariance = read_array<9>(j, "covariance");
  const json& has_heading = json_member(j, "has_heading");
  if (!has_heading.is_boolean()) throw InputError("GpsFix 'has_heading' must be true or false");
  f.has_heading = has_heading.get<bool>();
  f.heading_rad = json_number(j, "heading_rad");
  f.heading_variance_rad2 = json_number(j, "heading_variance_rad2");
  return f;
}
json PayloadTraits<GpsFix>::schema() {
  return json_schema::object({{"status", json_schema::integer("0 no fix, 1 fix, 2 differential, 3 estimate")},
                              {"position", json_schema::number_array(3, "x, y, z in the map frame, m")},
                              {"covariance", json_schema::number_array(9, "3x3 row-major, m²")},
                              {"has_heading", json{{"type", "boolean"}}},
                              {"heading_rad", json_schema::number("yaw in the map frame")},
                              {"heading_variance_rad2", json_schema::number()}},
                             {"status", "position", "covariance", "has_heading", "heading_rad", "heading_variance_rad2"},
                             "vtb.GpsFix");
}

json PayloadTraits<CompassHeading>::to_json(const CompassHeading& v) {
  return json{{"heading_rad", v.heading_rad}, {"variance_rad2", v.variance_rad2}};
}
CompassHeading PayloadTraits<CompassHeading>::from_json(const json& j) {
  return CompassHeading{json_number(j, "heading_rad"), json_number(j, "variance_rad2")};
}
json PayloadTraits<CompassHeading>::schema() {
  return json_schema::object({{"heading_rad", json_schema::number("yaw in the map frame, counter-clockwise from east")},
                              {"variance_rad2", json_schema::number()}},
                             {"heading_rad", "variance_rad2"}, "vtb.CompassHeading");
}

json PayloadTraits<SunDirection>::to_json(const SunDirection& v) {
  return json{{"visible", v.visible}, {"direction", v.direction}};
}
SunDirection PayloadTraits<SunDirection>::from_json(const json& j) {
  const json& visible = json_member(j, "visible");
  if (!visible.is_boolean()) throw InputError("SunDirection 'visible' must be true or false");
  return SunDirection{visible.get<bool>(), read_array<3>(j, "direction")};
}
json PayloadTraits<SunDirection>::schema() {
  return json_schema::object({{"visible", json{{"type", "boolean"}}},
                              {"direction", json_schema::number_array(3, "unit vector to the sun, sensor frame")}},
                             {"visible", "direction"}, "vtb.SunDirection");
}

json PayloadTraits<Inclination>::to_json(const Inclination& v) {
  return json{{"roll_rad", v.roll_rad}, {"pitch_rad", v.pitch_rad}};
}
Inclination PayloadTraits<Inclination>::from_json(const json& j) {
  return Inclination{json_number(j, "roll_rad"), json_number(j, "pitch_rad")};
}
json PayloadTraits<Inclination>::schema() {
  return json_schema::object({{"roll_rad", json_schema::number()}, {"pitch_rad", json_schema::number()}},
                             {"roll_rad", "pitch_rad"}, "vtb.Inclination");
}

std::string optical_frame(std::string_view camera_frame) { return std::string(camera_frame) + "_optical"; }

std::uint32_t Image::bytes_per_pixel(std::string_view encoding) {
  if (encoding == "mono8") return 1;
  if (encoding == "rgb8") return 3;
  if (encoding == "32FC1") return 4;
  if (encoding == "32SC1") return 4;
  return 0;
}

Image Image::make(std::uint32_t width, std::uint32_t height, std::string encoding) {
  const std::uint32_t bpp = bytes_per_pixel(encoding);
  if (bpp == 0) throw InputError(fmt::format("unknown image encoding '{}' (known: mono8, rgb8, 32FC1, 32SC1)", encoding));
  Image image;
  image.width = width;
  image.height = height;
  image.encoding = std::move(encoding);
  image.step = width * bpp;
  image.data.assign(static_cast<std::size_t>(image.step) * height, 0);
  return image;
}

void Image::validate() const {
  const std::uint32_t bpp = bytes_per_pixel(encoding);
  if (bpp == 0) throw InputError(fmt::format("Image: unknown encoding '{}' (known: mono8, rgb8, 32FC1, 32SC1)", encoding));
  if (static_cast<std::uint64_t>(step) < static_cast<std::uint64_t>(width) * bpp) {
    throw InputError(fmt::format("Image: step {} is shorter than a row of {} {} pixels", step, width, encoding));
  }
  if (!distortion.empty() && distortion.size() != 5) {
    throw InputError(fmt::format("Image: {} distortion coefficients (expected k1, k2, p1, p2, k3, or none)",
                                 distortion.size()));
  }
  if (data.size() != static_cast<std::uint64_t>(step) * height) {
    throw InputError(fmt::format("Image: {} bytes of data, expected step {} x height {} = {}", data.size(), step,
                                 height, static_cast<std::uint64_t>(step) * height));
  }
}

float Image::depth_at(std::uint32_t u, std::uint32_t v) const {
  float d = 0.0F;
  std::memcpy(&d, data.data() + static_cast<std::size_t>(v) * step + static_cast<std::size_t>(u) * 4, sizeof d);
  return d;  // the platform is little-endian (as the encoding)
}

namespace {
std::uint32_t image_uint(const json& j, std::string_view key) {
  const json& x = json_member(j, key);
  if (!x.is_number_unsigned() || x.get<std::uint64_t>() > 0xFFFFFFFFULL) {
    throw InputError(fmt::format("Image '{}' must be an unsigned 32-bit integer", key));
  }
  return x.get<std::uint32_t>();
}
}  // namespace

json PayloadTraits<Image>::to_json(const Image& v) {
  json j{{"width", v.width},   {"height", v.height}, {"encoding", v.encoding}, {"step", v.step},
         {"fx_px", v.fx_px},   {"fy_px", v.fy_px},   {"cx_px", v.cx_px},       {"cy_px", v.cy_px},
         {"data", base64_encode(v.data)}};
  if (!v.distortion.empty()) j["distortion"] = v.distortion;  // ideal pinholes keep their old bytes
  return j;
}

Image PayloadTraits<Image>::from_json(const json& j) {
  if (!j.is_object()) throw InputError("Image must be a JSON object");
  Image image;
  image.width = image_uint(j, "width");
  image.height = image_uint(j, "height");
  const json& encoding = json_member(j, "encoding");
  if (!encoding.is_string()) throw InputError("Image 'encoding' must be a string");
  image.encoding = encoding.get<std::string>();
  image.step = image_uint(j, "step");
  image.fx_px = json_number(j, "fx_px");
  image.fy_px = json_number(j, "fy_px");
  image.cx_px = json_number(j, "cx_px");
  image.cy_px = json_number(j, "cy_px");
  const json& data = json_member(j, "data");
  if (!data.is_string()) throw InputError("Image 'data' must be a base64 string");
  image.data = base64_decode(data.get_ref<const std::string&>());
  if (const auto d = j.find("distortion"); d != j.end()) {
    if (!d->is_array()) throw InputError("Image 'distortion' must be a list of numbers");
    for (const json& k : *d) {
      if (!k.is_number()) throw InputError("Image 'distortion' must be a list of numbers");
      image.distortion.push_back(k.get<double>());
    }
  }
  image.validate();
  return image;
}

json PayloadTraits<Image>::schema() {
  return json_schema::object(
      {{"width", json_schema::integer("pixels per row")},
       {"height", json_schema::integer("rows")},
       {"encoding", json_schema::string("mono8 | rgb8 | 32FC1 (depth along the optical axis, m, or disparity, px; "
                                        "little endian) | 32SC1 (object ids, uint32)")},
       {"step", json_schema::integer("bytes per row")},
       {"fx_px", json_schema::number("focal length, pixels (horizontal)")},
       {"fy_px", json_schema::number("focal length, pixels (vertical)")},
       {"cx_px", json_schema::number("principal point, column")},
       {"cy_px", json_schema::number("principal point, row")},
       {"data", json{{"type", "string"}, {"contentEncoding", "base64"}, {"description", "step x height bytes, rows top to bottom"}}},
       {"distortion", json{{"type", "array"}, {"items", {{"type", "number"}}},
                           {"description", "k1, k2, p1, p2, k3 (OpenCV radial-tangential); absent: ideal pinhole"}}}},
      {"width", "height", "encoding", "step", "fx_px", "fy_px", "cx_px", "cy_px", "data"}, "vtb.Image");
}

void TofFrame::validate() const {
  for (const Image* image : {&distance, &amplitude, &intensity}) {
    image->validate();
    if (image->encoding != "32FC1") {
      throw InputError(fmt::format("TofFrame: its images must be 32FC1 (got '{}')", image->encoding));
    }
    if (image->width != distance.width || image->height != distance.height) {
      throw InputError(fmt::format("TofFrame: its images must have one size (distance {}x{}, another {}x{})",
                                   distance.width, distance.height, image->width, image->height));
    }
  }
  if (!(modulation_hz > 0.0) || !std::isfinite(modulation_hz)) {
    throw InputError(fmt::format("TofFrame: modulation_hz must be positive (got {})", modulation_hz));
  }
  if (!(emitter_electrons >= 0.0) || !std::isfinite(emitter_electrons)) {
    throw InputError(fmt::format("TofFrame: emitter_electrons must be zero or positive (got {})", emitter_electrons));
  }
}

double TofFrame::unambiguous_range_m() const { return 299792458.0 / (2.0 * modulation_hz); }

json PayloadTraits<TofFrame>::to_json(const TofFrame& v) {
  return json{{"distance", PayloadTraits<Image>::to_json(v.distance)},
              {"amplitude", PayloadTraits<Image>::to_json(v.amplitude)},
              {"intensity", PayloadTraits<Image>::to_json(v.intensity)},
              {"modulation_hz", v.modulation_hz},
              {"emitter_electrons", v.emitter_electrons}};
}

TofFrame PayloadTraits<TofFrame>::from_json(const json& j) {
  if (!j.is_object()) throw InputError("TofFrame must be a JSON object");
  TofFrame f;
  f.distance = PayloadTraits<Image>::from_json(json_member(j, "distance"));
  f.amplitude = PayloadTraits<Image>::from_json(json_member(j, "amplitude"));
  f.intensity = PayloadTraits<Image>::from_json(json_member(j, "intensity"));
  f.modulation_hz = json_number(j, "modulation_hz");
  f.emitter_electrons = json_number(j, "emitter_electrons");
  f.validate();
  return f;
}

json PayloadTraits<TofFrame>::schema() {
  json image = PayloadTraits<Image>::schema();
  image.erase("$schema");
  image.erase("title");
  return json_schema::object(
      {{"distance", image},
       {"amplitude", image},
       {"intensity", image},
       {"modulation_hz", json_schema::number("modulation frequency, Hz (unambiguous range c / (2 f))")},
       {"emitter_electrons", json_schema::number("amplitude of a white Lambertian surface at 1 m facing the camera, "
                                                 "photo-electrons")}},
      {"distance", "amplitude", "intensity", "modulation_hz", "emitter_electrons"}, "vtb.TofFrame");
}

void register_sensor_types(Registry& registry) {
  registry.add_payload<Image>();
  registry.add_payload<TofFrame>();
  registry.add_payload<LaserScan>();
  registry.add_payload<Odometry>();
  registry.add_payload<ImuSample>();
  registry.add_payload<GpsFix>();
  registry.add_payload<CompassHeading>();
  registry.add_payload<SunDirection>();
  registry.add_payload<Inclination>();
  registry.add_payload<LandmarkObservations>();
  registry.add_payload<FilterStatistics>();
  sim::register_sim_sensors(registry);
}

}  // namespace vtb
