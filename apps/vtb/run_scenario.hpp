#pragma once
// Running a scenario end to end: load, override, build the board, schedule, summarize.
// `vtb run` and (later) `vtb replay` and sweeps share this.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"

namespace vtb::app {

struct RunOptions {
  std::string scenario_path;            ///< the scenario file
  std::filesystem::path out_dir;        ///< where summary.json (and more) go
  std::optional<std::uint64_t> seed;    ///< overrides the scenario's seed
  std::optional<double> duration_s;     ///< overrides the scenario's duration
  std::optional<double> realtime_factor;///< overrides the scenario's real-time factor
  std::vector<std::string> sets;        ///< --set component.param=value
  bool ideal = false;                   ///< switch every error model off (error.* components)
  /// Worker threads inside components (ray casting, particle weights); 0 = every core. Results do
  /// not depend on it (same seed => same outputs with any thread count).
  unsigned threads = 0;
  std::string record_path;              ///< --record FILE: record every output (overrides the record section's file)
  std::string replay_path;              ///< vtb replay: feed the scenario from this recording
  bool progress = true;                 ///< show progress on stderr
};

/// Loads the scenario with all command-line overrides applied (throws InputError).
[[nodiscard]] Scenario prepare_scenario(const RunOptions& options, const Registry& registry);

/// Runs the scenario and writes DIR/summary.json; returns the summary.
nlohmann::json run_scenario(const RunOptions& options, const Registry& registry);

}  // namespace vtb::app
