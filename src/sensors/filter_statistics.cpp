#include "vtb/sensors/filter_statistics.hpp"

#include <fmt/format.h>

#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"

namespace vtb {

using nlohmann::json;

json PayloadTraits<FilterStatistics>::to_json(const FilterStatistics& v) {
  json modes = json::array();
  for (const auto& m : v.modes) modes.push_back({{"x_m", m.x_m}, {"y_m", m.y_m}, {"heading_rad", m.heading_rad}, {"mass", m.mass}});
  return json{{"mode", v.mode},
              {"particle_count", v.particle_count},
              {"ess", v.ess},
              {"spread_xy_m", v.spread_xy_m},
              {"spread_heading_rad", v.spread_heading_rad},
              {"global_iterations", v.global_iterations},
              {"matched_landmarks", v.matched_landmarks},
              {"observations_used", v.observations_used},
              {"observations_skipped", v.observations_skipped},
              {"updates", v.updates},
              {"kidnaps", v.kidnaps},
              {"jumps", v.jumps},
              {"state", v.state},
              {"mean_nis", v.mean_nis},
              {"rival_evidence", v.rival_evidence},
              {"modes", modes}};
}

FilterStatistics PayloadTraits<FilterStatistics>::from_json(const json& j) {
  FilterStatistics v;
  const json& mode = json_member(j, "mode");
  if (!mode.is_string()) throw InputError("FilterStatistics 'mode' must be a string");
  v.mode = mode.get<std::string>();
  const auto count = [&](std::string_view key) {
    const json& c = json_member(j, key);
    if (!c.is_number_unsigned()) throw InputError(fmt::format("FilterStatistics '{}' must be a count", key));
    return c.get<std::uint64_t>();
  };
  v.particle_count = count("particle_count");
  v.ess = json_number(j, "ess");
  v.spread_xy_m = json_number(j, "spread_xy_m");
  v.spread_heading_rad = json_number(j, "spread_heading_rad");
  v.global_iterations = count("global_iterations");
  v.matched_landmarks = count("matched_landmarks");
  v.observations_used = count("observations_used");
  v.observations_skipped = count("observations_skipped");
  v.updates = count("updates");
  v.kidnaps = count("kidnaps");
  v.jumps = count("jumps");
  // Added later: optional, so that older recordings still read.
  if (j.contains("state")) {
    if (!j["state"].is_string()) throw InputError("FilterStatistics 'state' must be a string");
    v.state = j["state"].get<std::string>();
  }
  if (j.contains("mean_nis")) v.mean_nis = json_number(j, "mean_nis");
  if (j.contains("rival_evidence")) v.rival_evidence = json_number(j, "rival_evidence");
  if (j.contains("modes")) {
    if (!j["modes"].is_array()) throw InputError("FilterStatistics 'modes' must be an array");
    for (const json& m : j["modes"])
      v.modes.push_back({json_number(m, "x_m"), json_number(m, "y_m"), json_number(m, "heading_rad"), json_number(m, "mass")});
  }
  return v;
}

json PayloadTraits<FilterStatistics>::schema() {
  return json_schema::object(
      {{"mode", json_schema::string("uninitialized, global_search or tracking")},
       {"particle_count", json_schema::integer()},
       {"ess", json_schema::number("effective sample size after weighting")},
       {"spread_xy_m", json_schema::number()},
       {"spread_heading_rad", json_schema::number()},
       {"global_iterations", json_schema::integer("global-search iterations so far")},
       {"matched_landmarks", json_schema::integer("observations explained better than clutter")},
       {"observations_used", json_schema::integer()},
       {"observations_skipped", json_schema::integer("non-finite, unknown class / identity, ignored")},
       {"updates", json_schema::integer()},
       {"kidnaps", json_schema::integer("re-initializations so far")},
       {"jumps", json_schema::integer("estimates inconsistent with GPS / compass so far")},
       {"state", json_schema::string("searching, ambiguous or converged: the evidence's verdict")},
       {"mean_nis", json_schema::number("mean normalized innovation squared of the matched observations")},
       {"rival_evidence", json_schema::number("log-likelihood ratio of the estimate over its rival [nats]")},
       {"modes", json{{"type", "array"},
                      {"description", "places the belief holds (map frame), heaviest first"},
                      {"items", json_schema::object({{"x_m", json_schema::number()},
                                                     {"y_m", json_schema::number()},
                                                     {"heading_rad", json_schema::number()},
                                                     {"mass", json_schema::number("share of the weight")}},
                                                    {"x_m", "y_m", "heading_rad", "mass"}, "mode")}}}},
      {"mode", "particle_count", "ess", "spread_xy_m", "spread_heading_rad", "global_iterations", "matched_landmarks",
       "observations_used", "observations_skipped", "updates", "kidnaps", "jumps"},
      "vtb.FilterStatistics");
}

}  // namespace vtb
