#pragma once
// Foxglove views of vtb payloads: for payload types that have a Foxglove well-known schema, a
// recording gets view channels that Foxglove shows with no configuration:
//   "<topic>/foxglove"            foxglove.LaserScan (planar scans), foxglove.PointCloud (3D
//                                 scans), foxglove.PoseInFrame (poses, odometry, GPS fixes),
//                                 foxglove.SceneUpdate (landmarks), all with frame_id = the
//                                 sample's frame (the frame its data is expressed in);
//   "<topic>/foxglove/transforms" foxglove.FrameTransforms of the moving frames the topic's
//                                 samples carry (TopicFrames::moving: the localization's map ->
//                                 odom, the dead reckoning's odom -> base_link, the truth's
//                                 <its frame> -> base_link_truth; see recording_frames.hpp);
//   "<topic>/foxglove/location"   foxglove.LocationFix from GPS fixes (vtb.GpsFix), with the
//                                 map-frame position (x east, y north, z up) mapped to latitude /
//                                 longitude by an equirectangular projection about a configured
//                                 geodetic origin (GeodeticOrigin; planetocentric on a sphere);
//                                 frame_id TopicFrames::location_frame (the antenna or base_link);
//   "<topic>/foxglove"            for camera images (vtb.Image): foxglove.RawImage, or
//                                 foxglove.CompressedImage (png or jpeg, FoxgloveOptions::images)
//                                 for mono8 / rgb8 (depth images, 32FC1, stay RawImage); frame_id
//                                 optical_frame(<sample frame>) (x right, y down, z forward),
//                                 which the camera declares below its own frame;
//   "<topic>/foxglove/calibration" foxglove.CameraCalibration beside every image: the ideal
//                                 pinhole (K, P from the image's intrinsics, R = I, "plumb_bob"
//                                 with zero coefficients), frame_id the optical frame;
//   "<topic>/foxglove"            for time-of-flight frames (vtb.TofFrame): the distance image as a
//                                 foxglove.RawImage (32FC1, m); "<topic>/foxglove/amplitude" the
//                                 amplitude image (32FC1, electrons); "<topic>/foxglove/calibration"
//                                 as for a camera image;
//   "frames/foxglove/transforms"  foxglove.FrameTransforms of the fixed frames (FixedTransforms):
//                                 at the first view message and then at least every
//                                 FoxgloveOptions::fixed_period_ns, so that a seek finds them.
// Views are one-way: playback reads the vtb channel, never the view.

#include <array>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/board/frames.hpp"
#include "vtb/board/port.hpp"
#include "vtb/board/sample.hpp"
#include "vtb/core/geodetic.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb::record {

/// How camera images are viewed: foxglove.RawImage (exact, largest), or foxglove.CompressedImage
/// as PNG (lossless) or JPEG (lossy, smallest).
enum class ImageViewFormat { kRaw, kPng, kJpeg };
/// "raw" | "png" | "jpeg"; throws InputError with a suggestion otherwise.
[[nodiscard]] ImageViewFormat parse_image_view_format(const std::string& name);
[[nodiscard]] std::string_view to_string(ImageViewFormat format);

struct FoxgloveOptions {
  GeodeticOrigin origin;                   ///< for foxglove.LocationFix
  TimeNs fixed_period_ns = kNsPerSecond;   ///< the fixed transforms are repeated at least this often [ns]
  ImageViewFormat images = ImageViewFormat::kRaw;  ///< camera image views (mono8 / rgb8)
  int jpeg_quality = 90;                   ///< 1..100, for ImageViewFormat::kJpeg
};

/// A moving frame written from a topic's samples: their pose places `child` in `parent`. An
/// empty parent is the sample's own frame (the truth: base_link_truth in its frame).
struct MovingLink {
  std::string parent;
  std::string child;
};

/// What a topic's views need to know about frames.
struct TopicFrames {
  std::string location_frame = std::string(kBaseLinkFrame);  ///< LocationFix frame_id of GPS fixes
  std::vector<MovingLink> moving;                            ///< foxglove.FrameTransforms from the samples
  /// The recording's fixed frames: a moving link whose parent is not the sample's frame is
  /// composed with the fixed transform from its parent to that frame (may be null: no such link).
  std::shared_ptr<const FrameTree> fixed;
};

struct FoxgloveView {
  std::string topic_suffix;  ///< appended to the vtb topic: "/foxglove", "/foxglove/location", ...
  std::string schema_name;   ///< "foxglove.LaserScan"
  nlohmann::json schema;     ///< its JSON Schema
  /// The view message of a sample; null = nothing to write for this sample (a GPS without fix).
  /// May keep state (the mount schedule): one view instance per recorded topic.
  std::function<nlohmann::json(const AnySample&)> convert;
};

/// The Foxglove views for samples like `first` (its type; for laser scans, planar or 3D) with the
/// frames of their topic; empty if there are none.
[[nodiscard]] std::vector<FoxgloveView> foxglove_views(const AnySample& first, const TopicFrames& frames,
                                                       const FoxgloveOptions& options);

/// The fixed frames of a recording as foxglove.FrameTransforms on their own channel.
class FixedTransforms {
 public:
  static constexpr std::string_view kTopic = "frames/foxglove/transforms";
  FixedTransforms(const FrameTree& tree, TimeNs period_ns);
  [[nodiscard]] static std::string_view schema_name() { return "foxglove.FrameTransforms"; }
  [[nodiscard]] static nlohmann::json schema();
  /// The message due with a sample stamped `stamp`: every fixed link at the first call, again once
  /// `period_ns` has passed since the last one or time went back; null otherwise (always without
  /// fixed links).
  [[nodiscard]] nlohmann::json due(TimeNs stamp);

 private:
  std::vector<FrameLink> links_;
  TimeNs period_ns_;
  bool sent_ = false;
  TimeNs last_ = 0;
};

}  // namespace vtb::record
