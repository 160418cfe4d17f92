#pragma once
// The "remote sensing" global landmark map, made from a simulated world's ground-truth catalogue
// with the errors an orbital or aerial map has: position noise, missed landmarks (omission),
// false landmarks (commission), size errors, a minimum detectable size (the image resolution:
// small rocks are not in the map) and class confusion.
//
// What happens to each catalogue landmark of an included class, in this order:
//   1. smaller than the class's minimum detectable size (diameter) -> not in the map ("too small");
//   2. omitted with probability omission_rate ("omitted");
//   3. relabelled with probability confusion_rate to another included class present in the
//      world (uniformly among them) ("relabelled");
//   4. position + N(0, sigma^2) on x and y (sigma of its true class), z = truth; diameter and
//      height * (1 + N(0, size_error^2)), kept > 0; sigma_xy = the sigma used.
// Then, per class, false landmarks are added uniformly over the mapped area so that they make up
// about commission_rate of that class's map entries: their number is
// Poisson(commission_rate / (1 - commission_rate) * mapped), their sizes are those of randomly
// chosen mapped landmarks of the class (with the size error), z = ground height.
//
// True landmarks keep their catalogue id (so detections can be scored against the map); false
// ones get ids above the catalogue's largest. Every decision has its own random stream forked
// from `seed`, and every landmark draws all its numbers whether used or not, so changing one rate
// does not reshuffle the others. Same world + same config => identical map.
//
// Reused by `vtb map from-world` and by the scenario's `map` section.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "vtb/localization/landmark_map.hpp"
#include "vtb/world/heightfield.hpp"
#include "vtb/world/landmarks.hpp"

namespace vtb::world {
class World;
}

namespace vtb::localization {

struct MapFromWorldOptions {
  // Catalogue classes copied into the map (names as in the catalogue: tree, rock, crater, hill,
  // clutter). Clutter (bushes, stumps) is left out by default: maps do not show it.
  std::vector<std::string> classes{"tree", "rock", "crater", "hill"};
  // Horizontal position noise, 1-sigma on each of x and y [m], for classes without an entry in
  // sigma_m_per_class. 0.5 m is a good aerial tree map (they have 0.5-1.5 m).
  double sigma_m = 0.5;
  // Per-class position noise [m], e.g. {crater: 1.0}; overrides sigma_m for that class.
  std::map<std::string, double> sigma_m_per_class{};
  // Probability that a detectable landmark is missing from the map, in [0, 1].
  double omission_rate = 0.0;
  // Share of each class's map entries that are false landmarks, in [0, 0.9].
  double commission_rate = 0.0;
  // Relative 1-sigma error of the mapped diameter and height (0.1 = 10 %), >= 0.
  double size_error = 0.0;
  // Smallest diameter seen in the images [m] for classes without an entry in
  // min_size_m_per_class; landmarks with a smaller diameter are not in the map.
  double min_size_m = 0.0;
  // Per-class minimum detectable diameter [m]. Rocks: about 4 pixels of a 0.25 m/pixel orbital
  // image (HiRISE), so rocks under 1 m are not in the map.
  std::map<std::string, double> min_size_m_per_class{{"rock", 1.0}};
  // Probability that a mapped landmark carries another included class present in the world, in [0, 1].
  double confusion_rate = 0.0;
  // Seed of the map's random streams (the same seed gives the same map).
  std::uint64_t seed = 1;

  /// The position noise sigma of a class [m].
  [[nodiscard]] double sigma_for(const std::string& class_name) const;
  /// The minimum detectable diameter of a class [m].
  [[nodiscard]] double min_size_for(const std::string& class_name) const;
  /// Throws vtb::InputError naming the field, the bad value and the valid range.
  void validate() const;
};

/// Counts for one class (by true class for everything except in_map and false_added).
struct MapClassSummary {
  std::string class_name;
  std::size_t in_world = 0;    // catalogue landmarks of this class
  std::size_t too_small = 0;   // below the minimum detectable size
  std::size_t omitted = 0;     // detectable but missed
  std::size_t mapped = 0;      // true landmarks of this class in the map (under any class)
  std::size_t relabelled = 0;  // of those, mapped under another class
  std::size_t false_added = 0; // false landmarks of this class
  std::size_t in_map = 0;      // map entries carrying this class (true and false)
  double position_rms_m = 0.0; // RMS horizontal error of the mapped true landmarks (0 if none)
};

struct MapFromWorldSummary {
  std::vector<MapClassSummary> classes;  // in the order of config.classes
  std::size_t landmarks = 0;             // map entries
  std::size_t false_landmarks = 0;
  double area_m2 = 0.0;                  // the mapped area (commission draws over it)
};

struct MapFromWorldResult {
  LandmarkMap map;
  MapFromWorldSummary summary;
};

/// The map of `world`: its catalogue over its terrain extents, false landmarks on its ground.
[[nodiscard]] MapFromWorldResult map_from_world(const world::World& world, const MapFromWorldOptions& config);

/// The same from a bare catalogue: false landmarks are drawn over `area`; `ground_height_m`
/// gives their z (0 when empty). Validates the config (throws InputError).
[[nodiscard]] MapFromWorldResult map_from_catalogue(const world::LandmarkCatalogue& catalogue,
                                                    const world::Extents2& area, const MapFromWorldOptions& config,
                                                    const std::function<double(double, double)>& ground_height_m = {});

/// Reads a `from_world` block (keys = the config's field names; per-class maps as
/// `{class: value}`) over `config`'s current values. Unknown keys, wrong types and invalid values
/// throw InputError at file:line. `path` names the block in messages ("map.from_world").
void read_map_from_world_options(const YAML::Node& block, const std::string& file, const std::string& path,
                                MapFromWorldOptions& config);

}  // namespace vtb::localization
