#pragma once
// The results of a sweep: one record per run, the ranking of parameter sets by a metric, and the
// files they are written to (results.csv, sweep.json). sweep.json is the machine-readable form
// that resume and `vtb sweep merge` read back.

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vtb/experiment/sweep_spec.hpp"

namespace vtb::experiment {

enum class RunStatus { kOk, kFailed };
[[nodiscard]] const char* to_string(RunStatus status);

/// The outcome of one run.
struct RunRecord {
  RunSpec run;
  std::vector<std::pair<std::string, nlohmann::json>> parameters;  ///< the set's values
  RunStatus status = RunStatus::kFailed;
  std::string reason;   ///< why it failed ("exit status 1: ...", "killed by signal 9", "timeout after 5 s"); empty when ok
  std::string log;      ///< the worker's stdout+stderr, relative to the sweep directory
  bool resumed = false; ///< found finished from an earlier invocation (not rerun)
  /// wall_time_s (the worker's wall time), real_time_factor and every number in summary.json's
  /// "metrics" (nested objects flattened with '.'); nullopt where summary.json has null.
  std::map<std::string, std::optional<double>> metrics;
};

/// A sweep's results (complete, partial, one shard or merged shards).
struct SweepResults {
  std::string sweep_file;
  std::string description;
  std::string scenario;                 ///< as written in the sweep file
  std::optional<double> duration_s;
  std::vector<std::string> parameters;  ///< the varied parameters (columns)
  std::string rank_metric;
  Goal goal = Goal::kMinimize;
  std::string fingerprint;              ///< SweepSpec::fingerprint()
  std::string base_fingerprint;         ///< SweepSpec::base_fingerprint()
  std::vector<std::uint64_t> seeds;     ///< each set runs once per seed
  std::size_t total_runs = 0;           ///< runs of the whole sweep (all shards)
  std::vector<std::string> shards;      ///< the shards these results come from ("0/1" unsharded)
  std::vector<RunRecord> runs;          ///< sorted by run index

  /// An empty result set for `spec`.
  static SweepResults for_spec(const SweepSpec& spec);
  /// wall_time_s, real_time_factor, then every other metric seen in a run, alphabetically.
  [[nodiscard]] std::vector<std::string> metric_names() const;
};

/// Reads the numbers of one run's summary.json into a record's metrics (and sets wall_time_s
/// from total_wall_time_s). Returns false when `summary` is not a complete summary.
bool read_summary_metrics(const nlohmann::json& summary, RunRecord& record);

/// One parameter set's statistics of the rank metric over its seeds.
struct SetRanking {
  std::string set_id;
  std::vector<std::pair<std::string, nlohmann::json>> parameters;
  std::size_t runs = 0;    ///< runs of this set in the results
  std::size_t ok = 0;      ///< of which finished with the rank metric present
  std::size_t failed = 0;  ///< of which failed
  std::optional<double> mean, std, worst;  ///< over the ok runs; std is the sample std (0 for one run)
  /// Every seed of the set finished with the metric: only complete sets can be the best.
  bool complete = false;
};

/// Sets ranked best first: complete sets by mean (ties: worst, then set id), then incomplete sets.
[[nodiscard]] std::vector<SetRanking> rank_sets(const SweepResults& results);

/// results.csv text: id, set, seed, the parameters, status, the metrics (metric_names() order),
/// reason, log. Numbers in the shortest form that reads back exactly.
[[nodiscard]] std::string results_csv(const SweepResults& results);

[[nodiscard]] nlohmann::json to_json(const SweepResults& results);
/// Reads sweep.json back (throws InputError naming `file` on a malformed file).
[[nodiscard]] SweepResults results_from_json(const nlohmann::json& j, const std::string& file);
[[nodiscard]] SweepResults load_results(const std::filesystem::path& sweep_json);

/// Merges shard results of one sweep. Throws InputError when they come from different sweeps
/// (fingerprints differ) or a run appears twice with different outcomes.
[[nodiscard]] SweepResults merge_results(const std::vector<SweepResults>& parts);

}  // namespace vtb::experiment
