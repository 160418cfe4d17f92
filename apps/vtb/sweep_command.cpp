// `vtb sweep SWEEP.yaml --out DIR`: a parameter sweep in worker processes; `vtb sweep merge`.

#include <fmt/format.h>
#include <signal.h>

#include <csignal>
#include <filesystem>
#include <memory>

#include "commands.hpp"
#include "modules.hpp"
#include "progress.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/core/suggest.hpp"
#include "vtb/experiment/sweep_html.hpp"
#include "vtb/experiment/sweep_runner.hpp"

namespace vtb::app {

namespace fs = std::filesystem;
using namespace vtb::experiment;

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int) { g_interrupted = 1; }

/// Every varied parameter must name a component of the base scenario and one of its parameters
/// (checked before any worker starts, with the sweep file's line); `world.<field>` changes the
/// world section (as `vtb run --set` does) and is checked by the workers.
void check_parameters(const SweepSpec& spec) {
  const Scenario scenario = load_scenario(spec.scenario.string());
  const Registry registry = full_registry();
  std::vector<std::string> names;
  for (const auto& c : scenario.components) names.push_back(c.name);
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    const std::string& full = spec.parameters[i];
    const auto dot = full.find('.');
    const std::string component = full.substr(0, dot);
    const std::string param = full.substr(dot + 1);
    if (component == "world") continue;  // world.<field>: the world section, checked by the workers
    const ComponentSpec* c = scenario.find_component(component);
    if (c == nullptr) {
      throw InputError(fmt::format("the base scenario {} has no component '{}'", spec.scenario.string(), component),
                       spec.parameter_where[i], suggestion_for(component, names));
    }
    std::unique_ptr<Component> instance;
    try {
      instance = registry.create(ComponentContext{c->name, c->type, scenario.seed, nullptr});
    } catch (const Error&) {
      continue;  // an unknown type: the workers report it with the scenario's line
    }
    if (instance->find_param(param) == nullptr) {
      throw InputError(fmt::format("component '{}' ({}) has no parameter '{}'", component, c->type, param),
                       spec.parameter_where[i], suggestion_for(param, instance->param_names()));
    }
  }
}

void print_best(const SweepResults& results) {
  const auto ranking = rank_sets(results);
  if (ranking.empty() || !ranking.front().complete || !ranking.front().mean) {
    bool reported = false;
    for (const auto& r : results.runs) reported = reported || r.metrics.count(results.rank_metric) > 0;
    const auto names = results.metric_names();
    fmt::print("no parameter set finished all seeds with the metric '{}'{}\n", results.rank_metric,
               reported || results.runs.empty() ? std::string{}
                                                 : fmt::format(" (no run reported it; {})", suggestion_for(results.rank_metric, names)));
    return;
  }
  const auto& best = ranking.front();
  std::string values;
  for (const auto& [name, value] : best.parameters) values += fmt::format("{}{}={}", values.empty() ? "" : " ", name, value.dump());
  fmt::print("best set {}: {}  ({} mean {:.6g}, std {:.3g}, worst {:.6g} over {} seeds)\n", best.set_id, values,
             results.rank_metric, *best.mean, *best.std, *best.worst, best.ok);
}

struct SweepArgs {
  std::string sweep_file;
  std::string out;
  unsigned jobs = 1;
  unsigned threads_per_run = 1;
  std::string shard = "0/1";
  std::optional<double> timeout_s;
  bool quiet = false;
  bool list = false;
  std::vector<std::string> merge_dirs;
  std::string merge_out;
};

void run_sweep_command(const SweepArgs& args) {
  if (args.sweep_file.empty()) throw InputError("vtb sweep needs a SWEEP.yaml file (or: vtb sweep merge DIR... --out DIR)");
  const SweepSpec spec = load_sweep(args.sweep_file);
  check_parameters(spec);
  if (args.list) {
    const Shard shard = parse_shard(args.shard);
    std::size_t n = 0;
    for (const auto& run : expand_runs(spec)) {
      if (!shard.contains(run.index)) continue;
      std::string sets;
      for (const auto& a : spec.sets[run.set_index].assignments()) sets += " --set " + a;
      fmt::print("{:4d} {} --seed {}{}\n", run.index, run.id, run.seed, sets);
      ++n;
    }
    fmt::print("{}: {} of {} runs (shard {}), {} parameter sets x {} seeds\n", spec.path, n,
               spec.sets.size() * spec.seeds.size(), shard.to_string(), spec.sets.size(), spec.seeds.size());
    return;
  }
  if (args.out.empty()) throw InputError("vtb sweep needs --out DIR");
  make_output_directory(args.out, "sweep directory");

  RunnerOptions options;
  options.executable = fs::read_symlink("/proc/self/exe");
  options.out_dir = args.out;
  options.jobs = args.jobs;
  options.threads_per_run = args.threads_per_run;
  options.timeout_s = args.timeout_s;
  options.shard = parse_shard(args.shard);
  options.interrupted = &g_interrupted;
  const std::size_t shard_runs = [&] {
    std::size_t n = 0;
    for (const auto& r : expand_runs(spec)) n += options.shard.contains(r.index) ? 1 : 0;
    return n;
  }();
  auto progress = std::make_shared<Progress>(fmt::format("sweep {}", fs::path(spec.path).stem().string()), 0.0, "runs", stderr, true);
  bool started = false;
  options.on_progress = [&](const SweepProgress& p) {
    if (args.quiet) return;
    if (!started) {
      progress = std::make_shared<Progress>(fmt::format("sweep {}", fs::path(spec.path).stem().string()),
                                            static_cast<double>(p.total), "runs", stderr, true);
      started = true;
      if (p.resumed > 0) fmt::print(stderr, "resuming: {} of {} runs already finished\n", p.resumed, shard_runs);
    }
    progress->update(static_cast<double>(p.done), p.wall_s,
                     fmt::format("{} failed, {} running", p.failed, p.running));
  };
  options.on_run_finished = [&](const RunRecord& r) {
    if (args.quiet || r.status == RunStatus::kOk) return;
    fmt::print(stderr, "{}run {} failed: {} (log: {})\n", isatty(fileno(stderr)) ? "\r\033[K" : "", r.run.id, r.reason,
               (fs::path(args.out) / r.log).string());
  };

  struct sigaction action {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  struct sigaction old_int {}, old_term {};
  sigaction(SIGINT, &action, &old_int);
  sigaction(SIGTERM, &action, &old_term);
  const SweepOutcome outcome = run_sweep(spec, options);
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  const auto& p = outcome.progress;
  if (!args.quiet) {
    progress->finish(static_cast<double>(p.done), p.wall_s, fmt::format("{} failed", p.failed));
  }
  if (outcome.interrupted) {
    fmt::print(stderr, "interrupted: {} finished runs are in {}; rerun the same command to resume\n", p.done + p.resumed,
               (fs::path(args.out) / "results.csv").string());
    std::exit(130);
  }
  fmt::print("sweep {} (shard {}): {} runs, {} ran ({} failed), {} resumed, in {:.1f} s with {} job{}\n", spec.path,
             options.shard.to_string(), shard_runs, p.done, p.failed, p.resumed, p.wall_s, args.jobs,
             args.jobs == 1 ? "" : "s");
  print_best(outcome.results);
  fmt::print("results in {} and {}\n", (fs::path(args.out) / "results.csv").string(), (fs::path(args.out) / "sweep.html").string());
  if (p.failed > 0) {
    throw RuntimeError(fmt::format("{} of {} runs failed (reasons and logs in {})", p.failed, shard_runs,
                                   (fs::path(args.out) / "results.csv").string()));
  }
}

void run_merge_command(const SweepArgs& args) {
  if (args.merge_out.empty()) throw InputError("vtb sweep merge needs --out DIR");
  const fs::path out = args.merge_out;
  make_output_directory(out, "merged sweep directory");
  std::vector<SweepResults> parts;
  for (const auto& dir : args.merge_dirs) {
    SweepResults part = load_results(fs::path(dir) / "sweep.json");
    // Logs stay where they are; point at them from the merged directory.
    for (auto& run : part.runs) {
      run.log = fs::relative(fs::weakly_canonical(fs::path(dir) / run.log), fs::weakly_canonical(out)).string();
    }
    parts.push_back(std::move(part));
  }
  const SweepResults merged = merge_results(parts);
  write_sweep_outputs(merged, out);
  std::size_t failed = 0;
  for (const auto& r : merged.runs) failed += r.status == RunStatus::kFailed ? 1 : 0;
  fmt::print("merged {} directories: {} of {} runs ({} failed) into {}\n", parts.size(), merged.runs.size(),
             merged.total_runs, failed, out.string());
  if (merged.runs.size() < merged.total_runs) {
    fmt::print("note: {} runs are missing (shards not run or not merged)\n", merged.total_runs - merged.runs.size());
  }
  print_best(merged);
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand("sweep", "run a parameter sweep (see docs/sweeps.md): each run in its own worker process");
  cmd->add_option("SWEEP", args->sweep_file, "sweep file (YAML)");
  cmd->add_option("--out", args->out, "sweep directory: results.csv, sweep.json, sweep.html, runs/<id>/");
  cmd->add_option("--jobs,-j", args->jobs, "worker processes at once (default 1)")->check(CLI::Range(1u, 1024u));
  cmd->add_option("--threads-per-run", args->threads_per_run,
                  "threads inside each run (default 1: N jobs use N cores; 0 = every core)");
  cmd->add_option("--shard", args->shard, "run the I-th of N disjoint slices, I/N (default 0/1: all)");
  cmd->add_option("--timeout", args->timeout_s, "per-run wall-time limit in seconds (overrides the file; 0 = none)");
  cmd->add_flag("--quiet,-q", args->quiet, "no progress output");
  cmd->add_flag("--list", args->list, "check the sweep file and list its runs (of --shard) without running them");
  CLI::App* merge = cmd->add_subcommand("merge", "merge the results of a sweep's shards");
  merge->add_option("DIR", args->merge_dirs, "sweep directories (one per shard)")->required();
  merge->add_option("--out", args->merge_out, "the merged sweep directory")->required();
  merge->callback([args] { run_merge_command(*args); });
  cmd->callback([args, cmd] {
    if (cmd->got_subcommand("merge")) return;
    run_sweep_command(*args);
  });
}

}  // namespace vtb::app
