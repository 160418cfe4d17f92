#include "commands.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "modules.hpp"
#include "run_scenario.hpp"
#include "vtb/board/board.hpp"
#include "vtb/board/graph.hpp"
#include "vtb/core/error.hpp"
#include "vtb/experiment/network_svg.hpp"
#include "vtb/experiment/sweep_results.hpp"

namespace vtb::app {

using nlohmann::json;

namespace {

void add_scenario_options(CLI::App& cmd, RunOptions& o) {
  cmd.add_option("SCENARIO", o.scenario_path, "scenario file (YAML)")->required();
  cmd.add_option("--seed", o.seed, "override the scenario's seed");
  cmd.add_option("--duration", o.duration_s, "override the run duration (seconds of sim time)");
  cmd.add_option("--set", o.sets, "override a parameter: component.param=value (repeatable)")
      ->allow_extra_args(false)
      ->take_all();
  cmd.add_flag("--ideal", o.ideal, "switch every error model (error.*) off: ideal sensor data");
  cmd.add_option("--threads", o.threads,
                 "threads inside components (0 = every core; results are the same with any number)");
}

std::string default_out_dir(const std::string& scenario_path) {
  return (std::filesystem::path("out") / std::filesystem::path(scenario_path).stem()).string();
}

/// The drawing format of `vtb validate --graph FILE`, from FILE's extension.
enum class GraphFormat { kSvg, kDot };
GraphFormat graph_format(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".svg") return GraphFormat::kSvg;
  if (ext == ".dot") return GraphFormat::kDot;
  throw InputError(fmt::format("--graph {}: the file name must end in .svg (a drawing) or .dot (Graphviz text), not '{}'",
                               file.string(), ext.empty() ? "(no extension)" : ext));
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("run", "run a scenario; writes DIR/summary.json, DIR/report.html and DIR/metrics.csv");
  add_scenario_options(*cmd, *options);
  cmd->add_option("--out", *out, "output directory (default: out/<scenario name>)");
  cmd->add_option("--realtime", options->realtime_factor,
                  "pace sim time to wall time by this factor (1 = wall clock; 0 = as fast as possible)");
  cmd->add_option("--record", options->record_path, "record every output to this MCAP file (see the record section)");
  cmd->add_flag("--quiet,-q", *quiet, "no progress output");
  cmd->callback([options, out, quiet] {
    options->out_dir = out->empty() ? default_out_dir(options->scenario_path) : *out;
    options->progress = !*quiet;
    const json summary = run_scenario(*options, full_registry());
    fmt::print("{}: {:.1f} s of sim time in {:.2f} s (real-time factor {:.1f}); summary in {}, report {}\n",
               summary["scenario"].get<std::string>(), summary["sim_time_s"].get<double>(),
               summary["wall_time_s"].get<double>(), summary["real_time_factor"].get<double>(),
               (options->out_dir / "summary.json").string(), (options->out_dir / "report.html").string());
  });
}

void add_validate_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  auto graph_file = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("validate", "check a scenario (types, parameters, connections, cycles) without running it");
  add_scenario_options(*cmd, *options);
  cmd->add_option("--graph", *graph_file,
                  "draw the validated component network to FILE.svg (laid out) or FILE.dot (Graphviz text)");
  cmd->callback([options, graph_file] {
    const std::optional<GraphFormat> format =
        graph_file->empty() ? std::nullopt : std::optional(graph_format(*graph_file));
    const Registry registry = full_registry();
    Scenario scenario = prepare_scenario(*options, registry);
    Resources resources;
    apply_sections(registry, scenario, resources);
    const Board board(scenario, registry, &resources);
    if (format) {
      const BoardGraph graph = board_graph(board, registry);
      experiment::write_file_atomic(*graph_file,
                                    *format == GraphFormat::kSvg ? experiment::network_svg(graph) : to_dot(graph));
    }
    fmt::print("{}: ok ({} components, {} connections, {} scheduled changes, {:.1f} s){}\n", scenario.path,
               scenario.components.size(), scenario.connections.size(), scenario.schedule.size(), scenario.duration_s,
               format ? "; network drawn in " + *graph_file : std::string());
  });
}

namespace {

std::string markdown_escape(std::string text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

std::string describe_markdown(const json& d) {
  std::string md = fmt::format("## `{}`\n\n{}\n\n", d["type"].get<std::string>(), d["doc"].get<std::string>());
  if (d["periodic"].get<bool>()) md += "Runs periodically (parameters `rate_hz`, `phase_s`).\n\n";
  if (!d["inputs"].empty()) {
    md += "| input | type | kind | description |\n|---|---|---|---|\n";
    for (const auto& p : d["inputs"]) {
      md += fmt::format("| `{}` | `{}` | {} | {} |\n", p["name"].get<std::string>(), p["type"].get<std::string>(),
                        p["kind"].get<std::string>(), markdown_escape(p["doc"].get<std::string>()));
    }
    md += "\n";
  }
  if (!d["outputs"].empty()) {
    md += "| output | type | description |\n|---|---|---|\n";
    for (const auto& p : d["outputs"]) {
      md += fmt::format("| `{}` | `{}` | {} |\n", p["name"].get<std::string>(), p["type"].get<std::string>(),
                        markdown_escape(p["doc"].get<std::string>()));
    }
    md += "\n";
  }
  md += "| parameter | type | default | unit | valid | runtime | description |\n|---|---|---|---|---|---|---|\n";
  for (const auto& p : d["params"]) {
    const std::string def = p["required"].get<bool>() ? "*required*" : "`" + p["default"].dump() + "`";
    md += fmt::format("| `{}` | {} | {} | {} | {} | {} | {} |\n", p["name"].get<std::string>(),
                      p["type"].get<std::string>(), def, p["unit"].get<std::string>(),
                      markdown_escape(p["range"].get<std::string>()), p["runtime"].get<bool>() ? "yes" : "",
                      markdown_escape(p["doc"].get<std::string>()));
  }
  return md + "\n";
}

std::string describe_text(const json& d) {
  std::string text = fmt::format("{}\n  {}\n", d["type"].get<std::string>(), d["doc"].get<std::string>());
  if (d["periodic"].get<bool>()) text += "  periodic (rate_hz, phase_s)\n";
  if (!d["inputs"].empty()) text += "inputs:\n";
  for (const auto& p : d["inputs"]) {
    text += fmt::format("  {:<18} {:<28} {:<8} {}\n", p["name"].get<std::string>(), p["type"].get<std::string>(),
                        p["kind"].get<std::string>(), p["doc"].get<std::string>());
  }
  if (!d["outputs"].empty()) text += "outputs:\n";
  for (const auto& p : d["outputs"]) {
    text += fmt::format("  {:<18} {:<28} {}\n", p["name"].get<std::string>(), p["type"].get<std::string>(),
                        p["doc"].get<std::string>());
  }
  text += "parameters:\n";
  for (const auto& p : d["params"]) {
    std::string def = p["required"].get<bool>() ? "(required)" : "= " + p["default"].dump();
    if (!p["unit"].get<std::string>().empty()) def += " " + p["unit"].get<std::string>();
    std::string extra = p["range"].get<std::string>();
    if (p["runtime"].get<bool>()) extra += extra.empty() ? "runtime" : ", runtime";
    text += fmt::format("  {:<18} {:<9} {:<18} {}{}\n", p["name"].get<std::string>(), p["type"].get<std::string>(), def,
                        p["doc"].get<std::string>(), extra.empty() ? "" : " [" + extra + "]");
  }
  return text;
}

}  // namespace

void add_components_command(CLI::App& app) {
  auto type = std::make_shared<std::string>();
  auto markdown = std::make_shared<bool>(false);
  auto as_json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("components", "list component types, or show one type's ports and parameters");
  cmd->add_option("TYPE", *type, "a component type, e.g. util.gain");
  cmd->add_flag("--markdown", *markdown, "print the component reference as Markdown (docs/components.md)");
  cmd->add_flag("--json", *as_json, "print as JSON");
  cmd->callback([type, markdown, as_json] {
    const Registry registry = full_registry();
    std::vector<std::string> types = type->empty() ? registry.component_types() : std::vector<std::string>{*type};
    if (*markdown) {
      std::string md =
          "# Component reference\n\nGenerated by `vtb components --markdown` from the component registry; "
          "do not edit by hand (a test fails when this file is stale).\n\n"
          "Every component has the `enabled` switch. Periodic components have `rate_hz` and `phase_s`.\n\n";
      for (const auto& t : types) md += describe_markdown(registry.describe(t));
      std::cout << md;
      return;
    }
    if (*as_json) {
      json all = json::array();
      for (const auto& t : types) all.push_back(registry.describe(t));
      std::cout << all.dump(2) << "\n";
      return;
    }
    if (type->empty()) {
      for (const auto& t : types) {
        const auto* info = registry.find_component(t);
        fmt::print("{:<26} {}\n", t, info->doc);
      }
      fmt::print("\n`vtb components TYPE` shows a type's ports and parameters.\n");
      return;
    }
    std::cout << describe_text(registry.describe(*type));
  });
}

}  // namespace vtb::app
