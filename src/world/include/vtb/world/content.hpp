#pragma once
// What a terrain generator produces: ground, materials, objects and their ground-truth catalogue.

#include <cmath>
#include <optional>

#include "vtb/core/geometry.hpp"
#include "vtb/world/heightfield.hpp"
#include "vtb/world/landmarks.hpp"
#include "vtb/world/objects.hpp"

namespace vtb::world {

/// The sun of a world, for every sensor that sees it (cameras, the sun sensor).
struct Sun {
  double azimuth_rad = 2.356194490192345;     ///< clockwise from north (map +y)
  double elevation_rad = 0.6981317007977318;  ///< above the horizon
  /// The unit vector towards the sun in the world frame (x east, y north, z up).
  [[nodiscard]] Vec3 direction() const {
    return {std::sin(azimuth_rad) * std::cos(elevation_rad), std::cos(azimuth_rad) * std::cos(elevation_rad),
            std::sin(elevation_rad)};
  }
};

struct WorldContent {
  Heightfield heightfield;
  MaterialTable materials;  // indexed by the heightfield's cell materials and the objects' materials
  ObjectSet objects;
  LandmarkCatalogue catalogue;
  std::optional<Sun> sun;   // the world section's `sun`; sensors fall back to their own parameters
};

}  // namespace vtb::world
