#pragma once
// A parameter sweep: a base scenario, the parameter sets to try (grid, list, random or
// Latin-hypercube samples over ranges) and the seeds to repeat each set with. The file format is
// documented in docs/sweeps.md.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "vtb/core/error.hpp"

namespace vtb::experiment {

/// One parameter set: `component.param` -> value, in the order of SweepSpec::parameters.
struct ParameterSet {
  std::vector<std::pair<std::string, nlohmann::json>> values;
  /// Stable id of the set ("p" + 12 hex digits of a hash of the names and values).
  [[nodiscard]] std::string id() const;
  /// `--set` arguments, "component.param=value".
  [[nodiscard]] std::vector<std::string> assignments() const;
};

enum class Goal { kMinimize, kMaximize };

struct SweepSpec {
  std::string path;                      ///< the sweep file (for messages)
  std::string description;               ///< free text (default: empty)
  std::filesystem::path scenario;        ///< the base scenario, resolved against the sweep file's folder
  std::string scenario_as_written;       ///< the `scenario:` value as written in the file
  std::optional<double> duration_s;      ///< overrides the scenario's duration (default: the scenario's)
  std::vector<std::string> parameters;   ///< every varied `component.param`, in order of first appearance
  std::vector<SourceLocation> parameter_where;  ///< where each parameter is first named in the sweep file
  std::vector<ParameterSet> sets;        ///< grid sets, then list sets, then samples (duplicates removed)
  std::vector<std::uint64_t> seeds{1};   ///< each set runs once per seed (default: [1])
  std::string rank_metric;               ///< the metric sweep.html ranks by (required)
  Goal goal = Goal::kMinimize;           ///< min (default) or max
  double timeout_s = 0.0;                ///< per run, wall seconds; 0 = no limit (default)

  /// Checks the invariants the parser guarantees (throws InputError).
  void validate() const;
  /// A fingerprint of what makes two sweeps the same (scenario content, duration, sets, seeds):
  /// merge refuses shards of different sweeps.
  [[nodiscard]] std::string fingerprint() const;
  /// The part of the fingerprint that finished runs depend on (scenario content, duration): resume
  /// reuses runs only when it matches, so sets and seeds may be added to a sweep and resumed.
  [[nodiscard]] std::string base_fingerprint() const;
};

/// One run of a sweep: a parameter set with a seed.
struct RunSpec {
  std::size_t index = 0;      ///< position in the full sweep (set-major, then seed)
  std::size_t set_index = 0;  ///< into SweepSpec::sets
  std::string set_id;         ///< ParameterSet::id()
  std::uint64_t seed = 0;
  /// "<set id>-s<seed>": stable across shards and reruns (derived from the values and the seed).
  std::string id;
};

/// Reads a sweep file. Bad input throws InputError with file:line and, for misspelled keys,
/// a suggestion.
[[nodiscard]] SweepSpec load_sweep(const std::filesystem::path& path);
/// Parses sweep text; `path` names the file in messages and anchors the relative scenario path.
[[nodiscard]] SweepSpec parse_sweep(const std::string& text, const std::filesystem::path& path);

/// Every run of the sweep, in index order.
[[nodiscard]] std::vector<RunSpec> expand_runs(const SweepSpec& spec);

/// `--shard I/N`: the runs whose index % N == I (a deterministic, disjoint partition).
struct Shard {
  std::size_t index = 0;
  std::size_t count = 1;
  [[nodiscard]] bool contains(std::size_t run_index) const { return run_index % count == index; }
  [[nodiscard]] std::string to_string() const;
};
/// Parses "I/N" (0 <= I < N); throws InputError.
[[nodiscard]] Shard parse_shard(const std::string& text);

/// `count` points in [0,1)^dims: independent uniform samples, or a Latin hypercube (each
/// dimension's range cut into `count` equal strata, one point per stratum, strata shuffled per
/// dimension). Deterministic for a seed (mt19937_64, portable).
[[nodiscard]] std::vector<std::vector<double>> unit_samples(std::size_t count, std::size_t dims, std::uint64_t seed,
                                                            bool latin_hypercube);

}  // namespace vtb::experiment
