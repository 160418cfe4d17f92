#pragma once
// Landmark maps for the Visual GPS particle filter.
//
// A *global* landmark map is made from remote sensing (orbital / aerial images, DEMs): trees,
// rocks, craters... with a class, a size and a position uncertainty, in the metric map frame.
// The same file format as the world's landmark catalogue (vtb/world/landmarks.hpp):
//
//   CSV:     header `id,class,x,y,z,diameter,height,sigma_xy` (any column order, every column
//            required, no others); metres in the map frame; '#' starts a comment line.
//   GeoJSON: a FeatureCollection of Point features, coordinates [x, y] or [x, y, z] in the map
//            frame (metres, no reprojection); properties id (integer), class (string),
//            sigma_xy (number, metres), diameter and height (numbers, metres, optional: 0).
//            Other properties are ignored.
//
// Class names are interned into small integer ids (ClassId) so that the filter's inner loop
// compares integers. A diameter or height of 0 means "unknown" (no size term in the likelihood).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "vtb/world/geojson.hpp"

namespace vtb::localization {

/// Small integer naming a landmark class ("tree", "rock", ...) within one LandmarkMap.
using ClassId = std::uint16_t;

struct Landmark {
  std::uint32_t id = 0;      ///< unique within the map
  ClassId class_id = 0;      ///< interned class name, see LandmarkMap::class_name()
  double x = 0.0;            ///< map frame [m]
  double y = 0.0;            ///< map frame [m]
  double z = 0.0;            ///< map frame [m]
  double diameter = 0.0;     ///< [m], 0 = unknown
  double height = 0.0;       ///< [m], 0 = unknown
  double sigma_xy = 0.0;     ///< 1-sigma horizontal position uncertainty of the map [m], >= 0

  friend bool operator==(const Landmark&, const Landmark&) = default;
};

class LandmarkMap {
 public:
  LandmarkMap() = default;

  /// The id of `class_name`, added to the class table if new. Throws InputError for an empty
  /// name or when more than 65535 classes would exist.
  ClassId intern_class(std::string_view class_name);
  /// The id of `class_name`, or nullopt if no landmark class of that name exists.
  [[nodiscard]] std::optional<ClassId> find_class(std::string_view class_name) const;
  [[nodiscard]] const std::string& class_name(ClassId id) const;
  [[nodiscard]] std::size_t class_count() const { return class_names_.size(); }
  [[nodiscard]] std::span<const std::string> class_names() const { return class_names_; }

  /// Appends a landmark of class `class_name`. Throws InputError for non-finite values, negative
  /// sizes / sigma, or a duplicate id.
  void add(std::uint32_t id, std::string_view class_name, double x, double y, double z, double diameter,
           double height, double sigma_xy);
  /// Appends a landmark whose class_id was interned in this map.
  void add(const Landmark& landmark);

  [[nodiscard]] std::span<const Landmark> landmarks() const { return landmarks_; }
  [[nodiscard]] const Landmark& operator[](std::size_t i) const { return landmarks_[i]; }
  [[nodiscard]] std::size_t size() const { return landmarks_.size(); }
  [[nodiscard]] bool empty() const { return landmarks_.empty(); }
  /// Number of landmarks of one class.
  [[nodiscard]] std::size_t count(ClassId class_id) const;
  /// Index of the landmark with this id, or nullopt.
  [[nodiscard]] std::optional<std::size_t> find(std::uint32_t id) const;

  /// Same landmarks, same class names for each landmark (class ids may differ in order).
  friend bool operator==(const LandmarkMap& a, const LandmarkMap& b);

  // --- Files -----------------------------------------------------------------------------------
  // Readers throw vtb::InputError naming the file and line (CSV) or feature index (GeoJSON) for
  // malformed content (a header without rows, an empty FeatureCollection: an empty map). Writers throw vtb::RuntimeError if the file cannot
  // be written. Numbers are written in shortest round-trip form: read(write(m)) == m exactly.
  // GeoJSON is world/geojson.hpp's: longitude/latitude coordinates by `mapping`, the local
  // position in properties x_m, y_m, z_m (which the reader uses).

  /// Reads `.csv`, `.geojson` or `.json` by extension.
  [[nodiscard]] static LandmarkMap read(const std::filesystem::path& path);
  void write(const std::filesystem::path& path,
             const world::GeodeticMapping& mapping = world::geodetic_mapping(GeodeticOrigin{})) const;

  [[nodiscard]] static LandmarkMap from_csv(std::string_view text, const std::string& source_name);
  [[nodiscard]] static LandmarkMap from_geojson(std::string_view text, const std::string& source_name);
  [[nodiscard]] std::string to_csv() const;
  [[nodiscard]] std::string to_geojson(const world::GeodeticMapping& mapping = world::geodetic_mapping(GeodeticOrigin{})) const;

 private:
  void check(const Landmark& landmark) const;

  std::vector<std::string> class_names_;
  std::vector<Landmark> landmarks_;
  std::unordered_map<std::uint32_t, std::size_t> index_of_id_;
};

}  // namespace vtb::localization
