// vtb run | replay | validate: arguments to experiment::RunOptions, progress and results printed.

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli_options.hpp"
#include "commands.hpp"
#include "modules.hpp"
#include "progress.hpp"
#include "vtb/board/board.hpp"
#include "vtb/board/graph.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/experiment/network_svg.hpp"
#include "vtb/experiment/run.hpp"
#include "vtb/experiment/sweep_results.hpp"

namespace vtb::app {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

/// The drawing format of `vtb validate --graph FILE`, from FILE's extension.
enum class GraphFormat { kNone, kSvg, kDot };  // kNone: no --graph
GraphFormat graph_format(const fs::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".svg") return GraphFormat::kSvg;
  if (ext == ".dot") return GraphFormat::kDot;
  throw InputError(fmt::format("--graph {}: the file name must end in .svg (a drawing) or .dot (Graphviz text), not '{}'",
                               file.string(), ext.empty() ? "(no extension)" : ext));
}

/// The options a scenario run, a replay and a check share.
struct ScenarioFlags {
  experiment::RunOptions run;
  std::string out;     // --out ("" = the default)
  bool quiet = false;  // --quiet
};

void add_threads_option(CLI::App& cmd, experiment::RunOptions& o) {
  cmd.add_option("--threads", o.threads,
                 "threads inside components (0 = every core; results are the same with any number)");
}

void add_override_options(CLI::App& cmd, experiment::RunOptions& o) {
  add_seed_option(cmd, o.seed, "override the scenario's seed (0 .. 2^64-1)");
  cmd.add_option("--set", o.sets, "override a parameter: component.param=value (repeatable)")
      ->allow_extra_args(false)
      ->take_all();
}

void add_scenario_options(CLI::App& cmd, experiment::RunOptions& o) {
  cmd.add_option("SCENARIO", o.scenario_path, "scenario file (YAML)")->required();
  add_override_options(cmd, o);
  cmd.add_option("--duration", o.duration_s, "override the run duration (seconds of sim time)");
  cmd.add_flag("--ideal", o.ideal, "switch every error model off: ideal sensor data");
}

/// Runs with a progress display unless quiet; returns the summary.
json run_with_progress(experiment::RunOptions options, const std::string& label, bool quiet) {
  std::optional<Progress> progress;
  if (!quiet) {
    options.on_progress = [&](const experiment::RunProgress& p) {
      if (!progress) progress.emplace(label, p.total_s, "sim s");
      const std::string detail = fmt::format("rtf {:.0f}x", p.real_time_factor());
      if (p.finished) progress->finish(p.sim_s, p.wall_s, detail);
      else progress->update(p.sim_s, p.wall_s, detail);
    };
  }
  options.on_note = [](const std::string& note) { std::fprintf(stderr, "note: %s\n", note.c_str()); };
  return experiment::run(options, full_registry());
}

std::string default_out_dir(const fs::path& scenario_path, const std::string& suffix = {}) {
  return (fs::path("out") / (scenario_path.stem().string() + suffix)).string();
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto flags = std::make_shared<ScenarioFlags>();
  CLI::App* cmd = app.add_subcommand("run", "run a scenario; writes DIR/summary.json, DIR/report.html and DIR/metrics.csv");
  add_scenario_options(*cmd, flags->run);
  add_threads_option(*cmd, flags->run);
  cmd->add_option("--out", flags->out, "output directory (default: out/<scenario name>; created with its parents)");
  cmd->add_option("--realtime", flags->run.realtime_factor,
                  "pace sim time to wall time by this factor (1 = wall clock; 0 = as fast as possible)");
  cmd->add_option("--record", flags->run.record_path, "record every output to this MCAP file (see the record section)");
  cmd->add_flag("--quiet,-q", flags->quiet, "no progress output");
  cmd->callback([flags] {
    experiment::RunOptions& o = flags->run;
    o.out_dir = flags->out.empty() ? default_out_dir(o.scenario_path) : flags->out;
    const json summary = run_with_progress(o, "run " + o.scenario_path.stem().string(), flags->quiet);
    fmt::print("{}: {:.1f} s of sim time in {:.2f} s (real-time factor {:.1f}); summary in {}, report {}\n",
               summary["scenario"].get<std::string>(), summary["sim_time_s"].get<double>(),
               summary["wall_time_s"].get<double>(), summary["real_time_factor"].get<double>(),
               (o.out_dir / "summary.json").string(), (o.out_dir / "report.html").string());
  });
}

void add_replay_command(CLI::App& app) {
  auto flags = std::make_shared<ScenarioFlags>();
  CLI::App* cmd = app.add_subcommand("replay", "rerun a scenario's downstream chain on a recording, write DIR/summary.json");
  cmd->add_option("FILE", flags->run.replay_path, "the recording (MCAP)")->required();
  cmd->add_option("--scenario", flags->run.scenario_path, "the scenario whose chain runs on the recording")->required();
  cmd->add_option("--out", flags->out, "output directory (default: out/<scenario name>-replay; created with its parents)");
  add_override_options(*cmd, flags->run);
  cmd->add_option("--duration", flags->run.duration_s, "replay only this much (seconds of recording)");
  cmd->add_option("--record", flags->run.record_path, "record every output of the replay to this file");
  add_threads_option(*cmd, flags->run);
  cmd->add_flag("--quiet,-q", flags->quiet, "no progress output");
  cmd->callback([flags] {
    experiment::RunOptions& o = flags->run;
    o.out_dir = flags->out.empty() ? default_out_dir(o.scenario_path, "-replay") : flags->out;
    const json summary = run_with_progress(o, "replay " + o.scenario_path.stem().string(), flags->quiet);
    fmt::print("replay of {}: {:.1f} s in {:.2f} s (real-time factor {:.1f}); summary in {}, report {}\n",
               o.replay_path.string(), summary["sim_time_s"].get<double>(), summary["wall_time_s"].get<double>(),
               summary["real_time_factor"].get<double>(), (o.out_dir / "summary.json").string(),
               (o.out_dir / "report.html").string());
  });
}

void add_validate_command(CLI::App& app) {
  auto flags = std::make_shared<ScenarioFlags>();
  auto graph_file = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "validate", "check a scenario as `vtb run` does before it starts, without running it (writes only --graph)");
  add_scenario_options(*cmd, flags->run);
  cmd->add_option("--graph", *graph_file,
                  "draw the validated component network to FILE.svg (laid out) or FILE.dot (Graphviz text)");
  cmd->callback([flags, graph_file] {
    const GraphFormat format = graph_file->empty() ? GraphFormat::kNone : graph_format(*graph_file);
    const Registry registry = full_registry();
    const experiment::PreparedRun prepared(flags->run, registry);
    const Scenario& scenario = prepared.scenario();
    if (format != GraphFormat::kNone) {
      const BoardGraph graph = board_graph(prepared.board(), registry);
      write_output_file(*graph_file, format == GraphFormat::kSvg ? experiment::network_svg(graph) : to_dot(graph),
                        "--graph");
    }
    fmt::print("{}: ok ({} components, {} connections, {} scheduled changes, {:.1f} s){}\n", scenario.path,
               scenario.components.size(), scenario.connections.size(), scenario.schedule.size(), scenario.duration_s,
               format != GraphFormat::kNone ? "; network drawn in " + *graph_file : std::string());
  });
}

}  // namespace vtb::app
