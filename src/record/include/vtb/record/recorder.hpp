#pragma once
// Recording a run: every selected board output is written to a vtb recording as it is published,
// with the metadata that makes the run reproducible (scenario text, resolved parameters, seed and
// every component's stream seed, software version and git revision, start wall time).
//
// The scenario's `record` section (or `vtb run --record FILE`) selects what is recorded:
//   record:
//     file: run.mcap          # relative to the output directory unless absolute
//     topics: [laser.scan, "rover.*"]   # default: every output
//     compression: zstd       # zstd | lz4 | none
//     chunk_s: 1.0            # at most this much data is lost if the process is killed
//     foxglove: true          # add "<topic>/foxglove" view channels for Foxglove
//     max_rate_hz: 0          # keep at most this many samples per second per topic (0 = all);
//                             # a thinned recording is for viewing, not for bit-exact replay
//     geodetic_origin:        # where the map origin lies, for the foxglove.LocationFix view of
//       latitude_deg: 18.4447 #   GPS fixes (equirectangular about it on a sphere; see
//       longitude_deg: 77.4508#   foxglove.hpp). Defaults: Jezero crater on Mars,
//       altitude_m: 0         #   planetocentric, Mars' mean radius. For Earth data set
//       radius_m: 3389500     #   radius_m: 6371000 and the site's latitude/longitude.
//     images: raw             # Foxglove view of camera images (vtb.Image): raw (foxglove.RawImage,
//                             #   exact) | png (foxglove.CompressedImage, lossless, smaller) |
//                             #   jpeg (CompressedImage, lossy, smallest); depth images stay raw
//     jpeg_quality: 90        # 1..100, for images: jpeg

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vtb/board/board.hpp"
#include "vtb/record/foxglove.hpp"
#include "vtb/record/recording.hpp"

namespace vtb::record {

struct RecordOptions {
  std::filesystem::path file;           ///< the MCAP file to write
  std::vector<std::string> topics;      ///< "component.port" or "component.*"; empty = every output
  std::vector<SourceLocation> topics_where;  ///< where each of `topics` is written (empty when not from a file)
  mcap::Compression compression = mcap::Compression::kZstd;  ///< chunk compression
  double chunk_s = 1.0;                 ///< maximum chunk duration [s of sim time]
  bool foxglove = true;                 ///< also write Foxglove view channels
  double max_rate_hz = 0.0;             ///< per-topic sample rate limit (0 = record every sample)
  GeodeticOrigin geodetic_origin;       ///< map origin on the planet (foxglove.LocationFix views)
  ImageViewFormat images = ImageViewFormat::kRaw;  ///< Foxglove view of camera images
  int jpeg_quality = 90;                ///< 1..100 (images: jpeg)
  void validate() const;
};

/// Parses the scenario's `record` section (unknown keys are errors, located).
[[nodiscard]] RecordOptions parse_record_section(const ScenarioValue& section, const std::string& file);
[[nodiscard]] mcap::Compression parse_compression(const std::string& name);
/// The scenario's `record.geodetic_origin` (the default origin without one).
[[nodiscard]] GeodeticOrigin geodetic_origin_of(const Scenario& scenario);

struct RecorderSummary {
  std::uint64_t messages = 0;
  std::uint64_t topics = 0;
  std::uint64_t payload_bytes = 0;
  std::uint64_t file_bytes = 0;
};

/// Checks `options` (validate()) and that every `topics` entry names an output of `board`
/// (OutputBase::topic()); throws InputError located at the entry, with a suggestion. Writes nothing.
void check_selection(const Board& board, const RecordOptions& options);

class Recorder {
 public:
  /// Checks the options (check_selection; nothing is written when they are bad), opens the file,
  /// writes the run metadata, and taps every selected output of `board`.
  /// `run_metadata` values are stored as the "vtb.run" metadata record (JSON text per key).
  Recorder(Board& board, const RecordOptions& options, const nlohmann::json& run_metadata);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Finishes the file (summary, indexes) and renames it to its destination (until then it is
  /// written as "FILE.partial-PID" beside it, and the destination is untouched). Samples
  /// published afterwards are ignored.
  RecorderSummary close();
  /// Finishes the file of a run that failed and leaves it under its temporary name, which is
  /// returned (nothing when no message was recorded: then the file is removed). The destination
  /// is untouched. The destructor does this when close() was not called.
  std::optional<std::filesystem::path> close_partial();

 private:
  struct State;
  std::shared_ptr<State> state_;  // shared with the taps, which outlive close()
};

/// Section handler and component registration of the record module: the `record` section and
/// `playback.mcap`.
void register_record_types(Registry& registry);

/// The resolved parameters of every component of a board, as JSON (for metadata and summaries).
[[nodiscard]] nlohmann::json board_parameters(const Board& board);

}  // namespace vtb::record
