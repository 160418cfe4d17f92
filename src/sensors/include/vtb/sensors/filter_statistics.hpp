#pragma once
// vtb.FilterStatistics: the state of a localization filter after each update, as a payload (the
// Visual GPS publishes it; the recorder, the report and viewers read it).

#include <cstdint>
#include <string>
#include <vector>

#include "vtb/board/payload.hpp"

namespace vtb {

/// What a localization filter (the Visual GPS) did in its latest update. Every field is a function
/// of the scenario and the seed (wall time goes to the run summary's component timing).
struct FilterStatistics {
  std::string mode;                        ///< "uninitialized", "global_search", "tracking"
  std::uint64_t particle_count = 0;
  double ess = 0.0;                        ///< effective sample size after weighting
  double spread_xy_m = 0.0;                ///< position spread of the particles
  double spread_heading_rad = 0.0;
  std::uint64_t global_iterations = 0;     ///< global-search iterations so far
  std::uint64_t matched_landmarks = 0;     ///< observations of this update explained better than clutter
  std::uint64_t observations_used = 0;     ///< in this update
  std::uint64_t observations_skipped = 0;  ///< in this update: non-finite, unknown class / identity, ignored
  std::uint64_t updates = 0;               ///< updates so far
  std::uint64_t kidnaps = 0;               ///< re-initializations so far (kidnap + ambiguity switches)
  std::uint64_t jumps = 0;                 ///< estimates inconsistent with GPS / compass so far
  /// The evidence's verdict: "searching", "ambiguous" or "converged" (empty in recordings made
  /// before it existed).
  std::string state;
  double mean_nis = 0.0;        ///< mean normalized innovation squared of the matched observations
  double rival_evidence = 0.0;  ///< log-likelihood ratio of the estimate over its rival [nats], 0 = none
  /// The places the belief holds (map frame), heaviest first: one pose per mode with its mass.
  struct Mode {
    double x_m = 0.0, y_m = 0.0, heading_rad = 0.0, mass = 0.0;
    friend bool operator==(const Mode&, const Mode&) = default;
  };
  std::vector<Mode> modes;
  friend bool operator==(const FilterStatistics&, const FilterStatistics&) = default;
};

template <>
struct PayloadTraits<FilterStatistics> {
  static constexpr std::string_view name = "vtb.FilterStatistics";
  static nlohmann::json to_json(const FilterStatistics& v);
  static FilterStatistics from_json(const nlohmann::json& j);
  static nlohmann::json schema();
};

}  // namespace vtb
