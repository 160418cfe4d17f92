#pragma once
// The scenario's `map:` section: the global landmark map of the run (the Visual GPS matches local
// landmark maps against it). It becomes the run's shared resource
// std::shared_ptr<const localization::LandmarkMap>.
//
//   map:
//     file: maps/stand.csv     # CSV or GeoJSON (landmark_map.hpp), relative to the scenario file
//   map:
//     attachment: map.csv      # an attachment of the recording being replayed (`vtb replay`)
//
//   map:
//     from_world: {sigma_m: 0.5, omission_rate: 0.05}   # the world's truth catalogue with map
//                                                        # errors (localization/map_from_world.hpp)
//
// Exactly one source key. from_world's seed defaults to derive_seed(scenario seed, "map.from_world"),
// as in `vtb map from-world`, so the file that command writes is the map the run uses.
// An attachment is read through the run's `Attachments` resource (vtb/board/resources.hpp; a replay
// puts record::RecordingAttachments there), so this module needs no MCAP reader.

#include <optional>
#include <string>

#include "vtb/board/registry.hpp"
#include "vtb/localization/map_from_world.hpp"

namespace vtb::localization {

/// Handles the `map:` section (see above). Throws InputError with file:line for unknown keys,
/// missing / malformed map files (the map file's own line) and missing attachments.
void handle_map_section(const ScenarioValue& section, Scenario& scenario, Resources& resources);

/// A `map: from_world:` block: the map errors, and whether it gave its own seed (else the map
/// seed is derive_seed(scenario seed, "map.from_world")).
struct MapFromWorldSection {
  MapFromWorldOptions config;
  bool seed_given = false;
};

/// The scenario's `map: from_world:` block as handle_map_section reads it (`vtb map from-world`
/// starts from it); nullopt when the map section names another source or there is none. Throws
/// InputError, located, for a malformed section.
[[nodiscard]] std::optional<MapFromWorldSection> read_from_world_section(const Scenario& scenario);

/// One `from_world` value (a mapping of MapFromWorldOptions keys, or empty for the defaults).
[[nodiscard]] MapFromWorldSection read_from_world_block(const YAML::Node& value, const SourceLocation& where,
                                                        const Scenario& scenario);

}  // namespace vtb::localization
