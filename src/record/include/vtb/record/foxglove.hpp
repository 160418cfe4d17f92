#pragma once
// Foxglove views of vtb payloads: for payload types that have a Foxglove well-known schema
// (foxglove.LaserScan, foxglove.PointCloud, foxglove.PoseInFrame, foxglove.SceneUpdate), a
// recording gets a view channel "<topic>/foxglove" that Foxglove shows with no configuration.
// Views are one-way: playback reads the vtb channel, never the view.

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "vtb/board/sample.hpp"

namespace vtb::record {

struct FoxgloveView {
  std::string schema_name;   ///< "foxglove.LaserScan"
  nlohmann::json schema;     ///< its JSON Schema
  std::function<nlohmann::json(const AnySample&)> convert;
};

/// The Foxglove view for samples like `first` (its type; for laser scans, planar or 3D), if any.
[[nodiscard]] std::optional<FoxgloveView> foxglove_view(const AnySample& first);

}  // namespace vtb::record
