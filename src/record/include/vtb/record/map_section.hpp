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
// The handler lives in vtb_record because reading an attachment needs the MCAP reader, and
// vtb_record comes after vtb_localization in the module order.

#include <string>

#include "vtb/board/registry.hpp"

namespace vtb::record {

/// Resource put by `vtb replay` before the sections are applied: the recording being replayed.
struct ReplaySource {
  std::string path;
};

/// Handles the `map:` section (see above). Throws InputError with file:line for unknown keys,
/// missing / malformed map files (the map file's own line) and missing attachments.
void handle_map_section(const ScenarioValue& section, Scenario& scenario, Resources& resources);

/// The text of attachment `name` of the MCAP file `recording`; throws InputError (listing the
/// attachments there are) when it has none of that name.
[[nodiscard]] std::string read_attachment_text(const std::string& recording, const std::string& name);

}  // namespace vtb::record
