#include "vtb/sensors/filter_statistics.hpp"

#include <fmt/format.h>

#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"

namespace vtb {

using nlohmann::json;

json PayloadTraits<FilterStatistics>::to_json(const FilterStatistics& v) {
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
              {"jumps", v.jumps}};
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
       {"jumps", json_schema::integer("estimates inconsistent with GPS / compass so far")}},
      {"mode", "particle_count", "ess", "spread_xy_m", "spread_heading_rad", "global_iterations", "matched_landmarks",
       "observations_used", "observations_skipped", "updates", "kidnaps", "jumps"},
      "vtb.FilterStatistics");
}

}  // namespace vtb
