#pragma once
// One run of a scenario, end to end: load the scenario and apply the overrides, apply its
// sections (world, map, robot, record), wire a replay, build the board, check the recording's
// selection; then record, schedule, and write DIR/summary.json, DIR/report.html and
// DIR/metrics.csv. `vtb run`, `vtb replay` and `vtb validate` call this; sweeps run `vtb run`
// worker processes.
//
// The two halves are separate so that a check is the same code path as a run:
//   PreparedRun prepared(options, registry);  // every check; writes nothing (vtb validate stops here)
//   const RunSummary summary = prepared.execute();
// A run that fails before its first instant leaves no output: no recording, no summary.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"

namespace vtb {
class Board;
}

namespace vtb::experiment {

/// How far a run is, for a progress display (the library prints nothing).
struct RunProgress {
  double sim_s = 0.0;    ///< sim time covered so far [s]
  double total_s = 0.0;  ///< sim time the run covers [s]
  double wall_s = 0.0;   ///< wall time of the loop so far [s]
  bool finished = false; ///< the last call, after the loop
  [[nodiscard]] double real_time_factor() const { return wall_s > 0.0 ? sim_s / wall_s : 0.0; }
};

struct RunOptions {
  std::filesystem::path scenario_path;          ///< the scenario file (required)
  std::filesystem::path out_dir;                ///< summary.json, report.html, metrics.csv (required by execute())
  std::optional<std::uint64_t> seed;            ///< overrides the scenario's seed
  std::optional<double> duration_s;             ///< overrides the scenario's (or a replay's) duration [s], > 0
  std::optional<double> realtime_factor;        ///< overrides the scenario's real-time factor, >= 0
  std::vector<std::string> sets;                ///< `component.param=value` overrides
  bool ideal = false;                           ///< switch every error model off (ComponentKind::kErrorModel)
  /// Worker threads inside components (ray casting, particle weights); 0 = every core. Results do
  /// not depend on it (same seed => same outputs with any thread count).
  unsigned threads = 0;
  std::filesystem::path record_path;            ///< record every output here (instead of the record section's selection)
  std::filesystem::path replay_path;            ///< feed the scenario's chain from this recording (vtb replay)
  /// Called now and then while running and once at the end; empty = no progress reports.
  std::function<void(const RunProgress&)> on_progress;
  /// Called with notes for the user (a failed run's partial recording was kept as FILE); empty = none.
  std::function<void(const std::string&)> on_note;

  /// Throws InputError naming the option (scenario path empty, duration not finite and > 0, ...).
  void validate() const;
};

/// A scenario set up up to its start: every check `vtb run` makes, nothing written.
class PreparedRun {
 public:
  /// Loads, overrides, applies the sections, wires the replay, builds the board and checks the
  /// output paths and the recording's selection. Throws InputError (file:line:column where the
  /// problem is in a file). `registry` must outlive this object.
  PreparedRun(const RunOptions& options, const Registry& registry);
  ~PreparedRun();
  PreparedRun(const PreparedRun&) = delete;
  PreparedRun& operator=(const PreparedRun&) = delete;

  /// The scenario as built (overrides applied; for a replay, rewritten to play the recording).
  [[nodiscard]] const Scenario& scenario() const;
  [[nodiscard]] const Board& board() const;
  /// Sim time the run will cover [s].
  [[nodiscard]] double duration_s() const;

  /// Runs once: creates the output directory, records, schedules, writes summary.json, report.html
  /// and metrics.csv; returns what summary.json holds. A failure before the first instant removes
  /// what it had created.
  nlohmann::json execute();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// PreparedRun(options, registry).execute().
nlohmann::json run(const RunOptions& options, const Registry& registry);

}  // namespace vtb::experiment
