#pragma once
// Foxglove views of vtb payloads: for payload types that have a Foxglove well-known schema, a
// recording gets view channels that Foxglove shows with no configuration:
//   "<topic>/foxglove"            foxglove.LaserScan (planar scans), foxglove.PointCloud (3D
//                                 scans), foxglove.PoseInFrame (poses, odometry, GPS fixes),
//                                 foxglove.SceneUpdate (landmarks);
//   "<topic>/foxglove/transforms" foxglove.FrameTransforms from a true pose port named `truth`
//                                 (rover.truth): world -> base_link at every sample, and the
//                                 sensors' mounts base_link -> <sensor component> with it at the
//                                 first sample and then at least every FoxgloveOptions::
//                                 mount_period_ns, so that a seek anywhere finds them;
//   "<topic>/foxglove/location"   foxglove.LocationFix from GPS fixes (vtb.GpsFix), with the
//                                 map-frame position (x east, y north, z up) mapped to latitude /
//                                 longitude by an equirectangular projection about a configured
//                                 geodetic origin (GeodeticOrigin; planetocentric on a sphere);
//   "<topic>/foxglove"            for camera images (vtb.Image): foxglove.RawImage, or
//                                 foxglove.CompressedImage (png or jpeg, FoxgloveOptions::images)
//                                 for mono8 / rgb8 (depth images, 32FC1, stay RawImage); frame_id
//                                 "<sample frame>_optical" (x right, y down, z forward), whose
//                                 transform from the camera frame the recorder adds to the mounts.
// Views are one-way: playback reads the vtb channel, never the view.

#include <array>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/board/port.hpp"
#include "vtb/board/sample.hpp"
#include "vtb/core/geodetic.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb::record {

/// A sensor's mount on the rover base: frame `child_frame` (the sensor component's name, the
/// frame of its samples) at T_base_sensor.
struct MountTransform {
  std::string child_frame;
  Isometry3 T_base_sensor = Isometry3::Identity();
};

/// How camera images are viewed: foxglove.RawImage (exact, largest), or foxglove.CompressedImage
/// as PNG (lossless) or JPEG (lossy, smallest).
enum class ImageViewFormat { kRaw, kPng, kJpeg };
/// "raw" | "png" | "jpeg"; throws InputError with a suggestion otherwise.
[[nodiscard]] ImageViewFormat parse_image_view_format(const std::string& name);
[[nodiscard]] std::string_view to_string(ImageViewFormat format);

/// The frame of an image's optical axes for a camera whose samples are in `sensor_frame`.
[[nodiscard]] std::string optical_frame(std::string_view sensor_frame);

struct FoxgloveOptions {
  GeodeticOrigin origin;                   ///< for foxglove.LocationFix
  std::string base_frame = "base_link";    ///< child frame of the true pose
  std::vector<MountTransform> mounts;      ///< sensors' mounts on base_frame
  TimeNs mount_period_ns = kNsPerSecond;   ///< mounts are repeated at least this often [ns]
  ImageViewFormat images = ImageViewFormat::kRaw;  ///< camera image views (mono8 / rgb8)
  int jpeg_quality = 90;                   ///< 1..100, for ImageViewFormat::kJpeg
};

struct FoxgloveView {
  std::string topic_suffix;  ///< appended to the vtb topic: "/foxglove", "/foxglove/location", ...
  std::string schema_name;   ///< "foxglove.LaserScan"
  nlohmann::json schema;     ///< its JSON Schema
  /// The view message of a sample; null = nothing to write for this sample (a GPS without fix).
  /// May keep state (the mount schedule): one view instance per recorded topic.
  std::function<nlohmann::json(const AnySample&)> convert;
};

/// The Foxglove views for samples like `first` (its type; for laser scans, planar or 3D)
/// published by an output of `component` with `role` (the true pose gets the frame transforms);
/// empty if there are none.
[[nodiscard]] std::vector<FoxgloveView> foxglove_views(const AnySample& first, std::string_view component,
                                                       OutputRole role, const FoxgloveOptions& options);

}  // namespace vtb::record
