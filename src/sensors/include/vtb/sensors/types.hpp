#pragma once
// Sensor payload types: what simulated sensors, real sensors, playback and error models publish.
// Ideal simulated samples carry everything an error model needs (hit class, reflectivity,
// incidence angle), so an error chain can make them realistic without seeing the world.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/board/payload.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb {

/// What a laser beam hit. Stable numeric values: they are recorded.
enum class HitClass : std::uint8_t {
  kNone = 0,     ///< no return
  kGround = 1,   ///< terrain surface
  kRock = 2,
  kTree = 3,
  kClutter = 4,  ///< undergrowth, stumps: not landmarks
  kOther = 5,
};
[[nodiscard]] std::string_view to_string(HitClass c);
/// Parses "none", "ground", "rock", "tree", "clutter", "other"; throws InputError otherwise.
[[nodiscard]] HitClass parse_hit_class(std::string_view name);

/// A laser scan, 2D or 3D: one entry per beam in every per-beam vector (structure of arrays).
/// Beam directions are in the sensor frame (x forward, y left, z up): azimuth counter-clockwise
/// from x, elevation up from the x-y plane. A beam without return has range +infinity.
struct LaserScan {
  float range_min_m = 0.0F;
  float range_max_m = 0.0F;
  std::vector<float> azimuth_rad;
  std::vector<float> elevation_rad;  ///< all zero for a 2D scanner
  std::vector<float> range_m;        ///< +inf: no return
  std::vector<float> reflectivity;   ///< surface reflectivity [0, 1] of the hit (0 without return)
  std::vector<float> incidence_rad;  ///< angle between beam and surface normal (0 = head-on)
  std::vector<std::uint32_t> object_id;  ///< catalogue id of the hit object (0: terrain or none)
  std::vector<HitClass> hit_class;

  static constexpr float kNoReturn = std::numeric_limits<float>::infinity();

  [[nodiscard]] std::size_t size() const { return range_m.size(); }
  [[nodiscard]] bool has_return(std::size_t i) const { return std::isfinite(range_m[i]); }
  /// Resizes every per-beam vector to n beams (new beams: no return).
  void resize(std::size_t n);
  /// The beam's end point in the sensor frame (only meaningful with a return).
  [[nodiscard]] Vec3 point(std::size_t i) const;
  /// True when all per-beam vectors have the same length.
  [[nodiscard]] bool consistent() const;

  friend bool operator==(const LaserScan&, const LaserScan&) = default;
};

/// Wheel odometry: the rover's own estimate of its motion from commanded wheel motion.
struct Odometry {
  double linear_velocity_mps = 0.0;    ///< forward speed
  double angular_velocity_radps = 0.0; ///< yaw rate
  Pose2 pose;                          ///< integrated (dead-reckoned) pose in the odometry frame
  double distance_m = 0.0;             ///< path length driven so far
  friend bool operator==(const Odometry&, const Odometry&) = default;
};

/// An inertial measurement in the IMU frame.
struct ImuSample {
  std::array<double, 3> angular_velocity_radps{};  ///< gyro, x y z
  std::array<double, 3> specific_force_mps2{};     ///< accelerometer (gravity reaction included), x y z
  friend bool operator==(const ImuSample&, const ImuSample&) = default;
};

/// A position fix in the local map frame (x east, y north, z up). Also the type of the Visual GPS
/// output: a localization result is a virtual GPS.
struct GpsFix {
  enum class Status : std::uint8_t { kNoFix = 0, kFix = 1, kDifferential = 2, kEstimate = 3 };
  Status status = Status::kNoFix;
  std::array<double, 3> position{};         ///< m, map frame
  std::array<double, 9> covariance{};       ///< 3x3 row-major over x, y, z (m²)
  bool has_heading = false;                 ///< heading is set (compass-aided or an estimate)
  double heading_rad = 0.0;                 ///< yaw in the map frame, counter-clockwise from +x
  double heading_variance_rad2 = 0.0;
  friend bool operator==(const GpsFix&, const GpsFix&) = default;
};

/// A compass heading: yaw of the rover in the map frame, counter-clockwise from +x (east).
struct CompassHeading {
  double heading_rad = 0.0;
  double variance_rad2 = 0.0;
  friend bool operator==(const CompassHeading&, const CompassHeading&) = default;
};

/// The sun direction in the sensor frame (unit vector), when the sun is in the field of view.
struct SunDirection {
  bool visible = false;
  std::array<double, 3> direction{};
  friend bool operator==(const SunDirection&, const SunDirection&) = default;
};

/// Roll and pitch from an inclinometer.
struct Inclination {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  friend bool operator==(const Inclination&, const Inclination&) = default;
};

/// A camera image with its pinhole intrinsics. Rows top to bottom, pixels left to right; the
/// camera's optical frame has x right, y down, z along the optical axis (the sample's frame is
/// the camera component's sensor frame: x forward = optical z, y left = -optical x, z up =
/// -optical y). Encodings (the names of ROS / Foxglove):
///   "mono8" (1 byte per pixel), "rgb8" (3 bytes: red, green, blue),
///   "32FC1" (a little-endian float per pixel: depth along the optical axis in metres, NaN = no hit;
///           or a disparity in pixels),
///   "32SC1" (a little-endian 32-bit integer per pixel: a simulated camera's object ids, read as
///           uint32: the catalogue id, 0 for the terrain, 0xFFFFFFFF for the sky).
/// A pixel (u, v) with centre at integer coordinates sees the direction
/// ((u - cx_px) / fx_px, (v - cy_px) / fy_px, 1) in the optical frame; with `distortion` (OpenCV's
/// radial-tangential k1, k2, p1, p2, k3), those are the distorted normalized coordinates of the
/// direction.
struct Image {
  std::uint32_t width = 0;       ///< pixels per row
  std::uint32_t height = 0;      ///< rows
  std::string encoding = "mono8";
  std::uint32_t step = 0;        ///< bytes per row (>= width * bytes per pixel)
  double fx_px = 0.0;            ///< focal length in pixels, horizontal
  double fy_px = 0.0;            ///< focal length in pixels, vertical
  double cx_px = 0.0;            ///< principal point, column
  double cy_px = 0.0;            ///< principal point, row
  std::vector<std::uint8_t> data;  ///< step * height bytes
  std::vector<double> distortion;  ///< k1, k2, p1, p2, k3 of the lens (empty: an ideal pinhole)

  /// Bytes per pixel of an encoding (1, 3, 4); 0 for an unknown one.
  [[nodiscard]] static std::uint32_t bytes_per_pixel(std::string_view encoding);
  /// An image of the given size and encoding, zero-filled, step = width * bytes per pixel
  /// (throws InputError for an unknown encoding).
  [[nodiscard]] static Image make(std::uint32_t width, std::uint32_t height, std::string encoding);
  /// Throws InputError unless the encoding is known, step covers a row and data holds step * height bytes.
  void validate() const;
  /// The float of pixel (u, v) of a 32FC1 image.
  [[nodiscard]] float depth_at(std::uint32_t u, std::uint32_t v) const;

  friend bool operator==(const Image&, const Image&) = default;
};

/// One frame of a time-of-flight (continuous-wave, phase-measuring) depth camera, such as the
/// PMD cameras: three 32FC1 images of one size and one pinhole (Image's intrinsics and distortion):
///   distance   radial distance along each pixel's ray [m] (what the phase measures; not the depth
///              along the optical axis); NaN: no valid measurement
///   amplitude  amplitude of the modulated signal [photo-electrons]
///   intensity  mean signal per sample: the modulated light's offset plus the background light
///              (sun, sky) [photo-electrons]; what a PMD camera gives as its grey image
/// and the modulation it was measured with (the unambiguous range is c / (2 modulation_hz)), and
/// the emitter's strength: the amplitude a white Lambertian surface gives at 1 m, facing the camera
/// (error models that reason about reflected light need it).
struct TofFrame {
  Image distance;
  Image amplitude;
  Image intensity;
  double modulation_hz = 20e6;
  double emitter_electrons = 0.0;

  /// Throws InputError unless the three images are 32FC1 of one size and the numbers are positive
  /// and finite.
  void validate() const;
  /// c / (2 modulation_hz), m.
  [[nodiscard]] double unambiguous_range_m() const;

  friend bool operator==(const TofFrame&, const TofFrame&) = default;
};

/// The frame of an image's pixel axes (x right, y down, z forward) for a camera whose samples are
/// in `camera_frame`: "<camera_frame>_optical". The camera declares it as a child of its own frame.
[[nodiscard]] std::string optical_frame(std::string_view camera_frame);

template <>
struct PayloadTraits<LaserScan> {
  static constexpr std::string_view name = "vtb.LaserScan";
  static nlohmann::json to_json(const LaserScan& v);
  static LaserScan from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};
template <>
struct PayloadTraits<Odometry> {
  static constexpr std::string_view name = "vtb.Odometry";
  static nlohmann::json to_json(const Odometry& v);
  static Odometry from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};
template <>
struct PayloadTraits<ImuSample> {
  static constexpr std::string_view name = "vtb.Imu";
  static nlohmann::json to_json(const ImuSample& v);
  static ImuSample from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};
template <>
struct PayloadTraits<GpsFix> {
  static constexpr std::string_view name = "vtb.GpsFix";
  static nlohmann::json to_json(const GpsFix& v);
  static GpsFix from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};
template <>
struct PayloadTraits<CompassHeading> {
  static constexpr std::string_view name = "vtb.CompassHeading";
  static nlohmann::json to_json(const CompassHeading& v);
  static CompassHeading from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};
template <>
struct PayloadTraits<SunDirection> {
  static constexpr std::string_view name = "vtb.SunDirection";
  static nlohmann::json to_json(const SunDirection& v);
  static SunDirection from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};
template <>
struct PayloadTraits<Inclination> {
  static constexpr std::string_view name = "vtb.Inclination";
  static nlohmann::json to_json(const Inclination& v);
  static Inclination from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

template <>
struct PayloadTraits<Image> {
  static constexpr std::string_view name = "vtb.Image";
  static nlohmann::json to_json(const Image& v);
  static Image from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

template <>
struct PayloadTraits<TofFrame> {
  static constexpr std::string_view name = "vtb.TofFrame";
  static nlohmann::json to_json(const TofFrame& v);
  static TofFrame from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

class Registry;
/// Adds the sensor payload types and the sim.* components (the ideal simulated sensors).
void register_sensor_types(Registry& registry);

}  // namespace vtb
