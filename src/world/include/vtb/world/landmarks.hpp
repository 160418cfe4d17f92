#pragma once
// The ground-truth landmark catalogue: every rock, crater, tree, hill and clutter object a world
// contains. The file format (CSV or GeoJSON, chosen by the extension) is shared with the map
// module: CSV columns id,class,x,y,z,diameter,height,sigma_xy (metres, world frame); GeoJSON as
// in geojson.hpp (longitude/latitude coordinates, the local position in properties).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/world/geojson.hpp"

namespace vtb::world {

/// What a catalogue entry or a ray hit is. `none` = no hit, `terrain` = the ground mesh.
enum class ObjectClass : std::uint8_t { none, terrain, rock, crater, tree, hill, clutter };

[[nodiscard]] std::string_view to_string(ObjectClass c);
/// Parses "rock", "tree", ...; throws vtb::InputError (with a suggestion) for an unknown name.
[[nodiscard]] ObjectClass parse_object_class(std::string_view name);

/// Id of the terrain in hits (catalogue ids start at 1).
inline constexpr std::uint32_t kTerrainId = 0;
/// Id reported by a ray that hits nothing.
inline constexpr std::uint32_t kNoObjectId = 0xFFFFFFFFU;

/// One landmark. Conventions per class:
///  rock:    position = ground point under the rock centre; diameter = mean horizontal diameter;
///           height = exposed height above the ground.
///  crater:  position = centre of the floor (terrain height there); diameter = rim-to-rim;
///           height = rim crest above the floor (positive).
///  tree:    position = trunk axis at the ground; diameter = breast-height (1.3 m) diameter;
///           height = trunk height above ground.
///  hill:    position = summit; diameter = full width at half height; height = above surroundings.
///  clutter: bushes and stumps (not landmarks for detectors): like rocks / trees.
struct Landmark {
  std::uint32_t id = 0;
  ObjectClass cls = ObjectClass::rock;
  Vec3 position = Vec3::Zero();
  double diameter_m = 0.0;
  double height_m = 0.0;
  double sigma_xy_m = 0.0;  // position uncertainty (0 for ground truth; maps built from data set it)

  friend bool operator==(const Landmark&, const Landmark&) = default;
};

class LandmarkCatalogue {
 public:
  LandmarkCatalogue() = default;
  explicit LandmarkCatalogue(std::vector<Landmark> landmarks);

  /// Appends a landmark; ids must be unique (asserted).
  void add(const Landmark& landmark);
  [[nodiscard]] const std::vector<Landmark>& landmarks() const { return landmarks_; }
  [[nodiscard]] std::size_t size() const { return landmarks_.size(); }
  [[nodiscard]] bool empty() const { return landmarks_.empty(); }
  /// The landmark with this id, or nullptr.
  [[nodiscard]] const Landmark* find(std::uint32_t id) const;
  [[nodiscard]] std::size_t count(ObjectClass cls) const;
  /// Landmarks of one class (copied).
  [[nodiscard]] std::vector<Landmark> of_class(ObjectClass cls) const;

  friend bool operator==(const LandmarkCatalogue&, const LandmarkCatalogue&) = default;

 private:
  std::vector<Landmark> landmarks_;
};

/// Writes `.csv` (local metres) or `.geojson`/`.json` (by extension; anything else is an
/// InputError); GeoJSON coordinates are longitude/latitude by `mapping` (see geojson.hpp).
/// Throws vtb::RuntimeError when the file cannot be written.
void write_catalogue(const std::filesystem::path& path, const LandmarkCatalogue& catalogue,
                     const GeodeticMapping& mapping = geodetic_mapping(GeodeticOrigin{}));
/// Reads a file written by write_catalogue (or by hand). Bad content throws vtb::InputError
/// naming the file, the line (CSV) or feature index (GeoJSON) and what is wrong.
[[nodiscard]] LandmarkCatalogue read_catalogue(const std::filesystem::path& path);

/// The same as text (for tests and pipes).
[[nodiscard]] std::string catalogue_to_csv(const LandmarkCatalogue& catalogue);
[[nodiscard]] std::string catalogue_to_geojson(const LandmarkCatalogue& catalogue,
                                               const GeodeticMapping& mapping = geodetic_mapping(GeodeticOrigin{}));
/// `source_name` is used in error messages.
[[nodiscard]] LandmarkCatalogue catalogue_from_csv(std::string_view text, const std::string& source_name);
[[nodiscard]] LandmarkCatalogue catalogue_from_geojson(std::string_view text, const std::string& source_name);

}  // namespace vtb::world
