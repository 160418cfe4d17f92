#pragma once
// Runs a sweep: each run is a worker process (`vtb run ... --set ... --out DIR/runs/<id>`), up to
// `jobs` at once, each in its own process group with stdout+stderr in DIR/runs/<id>/log.txt.
// A crash, a nonzero exit or a timeout marks the run failed and the sweep goes on. A run whose
// DIR/runs/<id>/summary.json is complete is not run again (resume). After every finished run
// DIR/results.csv and DIR/sweep.json are rewritten atomically; DIR/sweep.html at the end.

#include <csignal>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "vtb/experiment/sweep_results.hpp"
#include "vtb/experiment/sweep_spec.hpp"

namespace vtb::experiment {

struct SweepProgress {
  std::size_t total = 0;    ///< runs this invocation has to do (resumed runs not counted)
  std::size_t done = 0;     ///< finished, ok or failed
  std::size_t failed = 0;
  std::size_t running = 0;
  std::size_t resumed = 0;  ///< skipped because already finished
  double wall_s = 0.0;      ///< since the sweep started
};

struct RunnerOptions {
  std::filesystem::path executable;   ///< the vtb binary the workers run (required)
  std::filesystem::path out_dir;      ///< the sweep directory (required)
  unsigned jobs = 1;                  ///< workers at once (default 1)
  /// Threads inside each worker (`vtb run --threads`); 0 = every core. The default 1 keeps N
  /// workers on N cores instead of N x cores threads competing (results do not depend on it).
  unsigned threads_per_run = 1;
  std::optional<double> timeout_s;    ///< overrides the sweep file's timeout (0 = none)
  Shard shard;                        ///< default 0/1: every run
  /// Called whenever a run starts or finishes.
  std::function<void(const SweepProgress&)> on_progress;
  /// Called when a run finishes (for a log line).
  std::function<void(const RunRecord&)> on_run_finished;
  /// When it becomes nonzero (a signal handler sets it) the workers are killed and the sweep
  /// returns with the runs finished so far (the unfinished ones are simply not in the results).
  const volatile std::sig_atomic_t* interrupted = nullptr;

  void validate() const;
};

struct SweepOutcome {
  SweepResults results;
  SweepProgress progress;
  bool interrupted = false;
};

/// Runs (this shard of) the sweep; throws InputError when the directory holds another sweep.
SweepOutcome run_sweep(const SweepSpec& spec, const RunnerOptions& options);

/// Writes results.csv, sweep.json and sweep.html into `dir`.
void write_sweep_outputs(const SweepResults& results, const std::filesystem::path& dir);

}  // namespace vtb::experiment
