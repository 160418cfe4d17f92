#include "run_scenario.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <fstream>

#include "progress.hpp"
#include "vtb/board/board.hpp"
#include "vtb/board/graph.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/version.hpp"
#include "vtb/errors/register.hpp"
#include "vtb/experiment/report.hpp"
#include "vtb/experiment/run_trace.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/record/playback.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/world/world.hpp"

namespace vtb::app {

using nlohmann::json;

Scenario prepare_scenario(const RunOptions& options, const Registry& registry) {
  Scenario scenario = load_scenario(options.scenario_path);
  if (options.seed) scenario.seed = *options.seed;
  if (options.duration_s) {
    if (!(*options.duration_s > 0.0)) throw InputError("--duration must be a positive number of seconds");
    scenario.duration_s = *options.duration_s;
  }
  if (options.realtime_factor) {
    if (!(*options.realtime_factor >= 0.0)) throw InputError("--realtime must be >= 0 (0 = as fast as possible)");
    scenario.realtime_factor = *options.realtime_factor;
  }
  for (const auto& s : options.sets) add_override(scenario, s);
  if (options.ideal) disable_error_models(scenario, registry);
  return scenario;
}

namespace {

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

json component_summary(const Component& c) {
  std::uint64_t published = 0;
  std::uint64_t dropped = 0;
  json outputs = json::object();
  for (const auto& out : c.outputs()) {
    published += out->published();
    outputs[out->name()] = {{"type", out->type().name}, {"published", out->published()}, {"suppressed", out->suppressed()}};
  }
  json inputs = json::object();
  for (const auto& in : c.inputs()) {
    dropped += in->dropped();
    inputs[in->name()] = {{"type", in->type().name},
                          {"connected", in->connected()},
                          {"received", in->received()},
                          {"dropped", in->dropped()}};
  }
  json params = json::object();
  for (const auto& p : c.params()) params[p->name()] = p->value_json();
  std::string state = "ran";
  if (!c.enabled()) state = c.has_bypass() ? "disabled (bypassed: input passed through unchanged)" : "disabled (published nothing)";
  return json{{"type", c.type()},
              {"state", state},
              {"published", published},
              {"dropped", dropped},
              {"time_s", static_cast<double>(c.stats().time_ns) * 1e-9},
              {"ticks", c.stats().ticks},
              {"reactions", c.stats().reactions},
              {"stream_seed", c.stream_seed()},
              {"params", params},
              {"outputs", outputs},
              {"inputs", inputs},
              {"report", c.report()}};
}

void write_json(const std::filesystem::path& path, const json& j) {
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw RuntimeError(fmt::format("cannot write {}", tmp));
    out << j.dump(2) << "\n";
    if (!out) throw RuntimeError(fmt::format("writing {} failed", tmp));
  }
  std::filesystem::rename(tmp, path);
}

/// report.html and metrics.csv beside summary.json.
void write_report_files(const std::filesystem::path& dir, const json& summary, const experiment::RunTrace& trace,
                        const Resources& resources, BoardGraph network) {
  experiment::ReportInputs in;
  in.summary = summary;
  in.trace = &trace;
  in.network = std::move(network);
  const auto* world = resources.find<world::World>();
  if (const auto* map = resources.find<localization::LandmarkMap>()) {
    // The run's global map (what the Visual GPS matches against), not the truth.
    for (const auto& l : map->landmarks())
      in.map.push_back({l.x, l.y, l.diameter, std::string(map->class_name(l.class_id))});
    in.map_source = "global map";
  } else if (world) {
    // The world's truth catalogue (landmark classes only, largest first, at most 20 000).
    for (const auto& l : world->catalogue().landmarks()) {
      if (l.cls == world::ObjectClass::clutter || l.cls == world::ObjectClass::none) continue;
      in.map.push_back({l.position.x(), l.position.y(), l.diameter_m, std::string(world::to_string(l.cls))});
    }
    constexpr std::size_t kMaxDrawn = 20000;
    if (in.map.size() > kMaxDrawn) {
      std::nth_element(in.map.begin(), in.map.begin() + kMaxDrawn, in.map.end(),
                       [](const auto& a, const auto& b) { return a.diameter > b.diameter; });
      in.map.resize(kMaxDrawn);
    }
    in.map_source = "world truth";
  }
  if (world) in.terrain = experiment::render_terrain(*world);
  experiment::write_metrics_csv(dir / "metrics.csv", trace);
  experiment::write_report(dir / "report.html", in);
}

}  // namespace

json run_scenario(const RunOptions& options, const Registry& registry) {
  const auto wall_start = std::chrono::steady_clock::now();
  std::optional<tbb::global_control> thread_limit;
  if (options.threads > 0) thread_limit.emplace(tbb::global_control::max_allowed_parallelism, options.threads);
  Scenario scenario = prepare_scenario(options, registry);
  Resources resources;
  resources.put(std::shared_ptr<const Registry>(&registry, [](const Registry*) {}));  // for playback
  if (!options.replay_path.empty()) {
    resources.put(std::shared_ptr<const Attachments>(std::make_shared<const record::RecordingAttachments>(options.replay_path)));
  }
  apply_sections(registry, scenario, resources);

  SchedulerOptions sched;
  sched.duration = seconds_to_ns(scenario.duration_s);
  sched.realtime_factor = scenario.realtime_factor;
  std::vector<std::string> replaced;
  if (!options.replay_path.empty()) {
    replaced = record::apply_replay(scenario, options.replay_path, registry);
    record::RecordingReader reader(options.replay_path, registry);
    const auto run = reader.metadata("vtb.run");
    const auto it = run.find("sim_start_ns");
    sched.start_time = it != run.end() ? std::stoll(it->second) : reader.start_time();
    if (!options.duration_s) sched.duration = reader.end_time() - sched.start_time;
  }
  Board board(scenario, registry, &resources);

  std::error_code ec;
  std::filesystem::create_directories(options.out_dir, ec);
  if (ec) throw InputError(fmt::format("cannot create the output directory {}: {}", options.out_dir.string(), ec.message()));

  std::optional<record::RecordOptions> record_options;
  if (const auto* from_section = resources.find<record::RecordOptions>()) record_options = *from_section;
  if (!options.record_path.empty()) {
    // --record FILE records every output at full rate (the record section's selection is for
    // the scenario's own recording).
    record_options.emplace();
    record_options->file = options.record_path;
  }
  std::unique_ptr<record::Recorder> recorder;
  if (record_options) {
    if (record_options->file.is_relative() && options.record_path.empty()) {
      record_options->file = options.out_dir / record_options->file;
    }
    recorder = std::make_unique<record::Recorder>(
        board, *record_options,
        json{{"sim_start_ns", std::to_string(sched.start_time)},
             {"duration_s", std::to_string(ns_to_seconds(sched.duration))},
             {"replay_of", options.replay_path}});
  }

  const double total_s = ns_to_seconds(sched.duration);
  Progress progress((options.replay_path.empty() ? "run " : "replay ") + std::filesystem::path(scenario.path).stem().string(),
                    total_s);
  if (options.progress) {
    sched.progress = [&](TimeNs sim, double wall) {
      const double rtf = wall > 0 ? ns_to_seconds(sim) / wall : 0.0;
      progress.update(ns_to_seconds(sim), wall, fmt::format("sim s, rtf {:.0f}x", rtf));
    };
  }
  const experiment::TraceCollector trace(board, sched.start_time);
  Scheduler scheduler(board, sched);
  const RunSummary run = scheduler.run();
  if (options.progress) {
    progress.finish(ns_to_seconds(run.sim_time), run.wall_seconds,
                    fmt::format("sim s, rtf {:.0f}x", run.real_time_factor()));
  }
  json recording = nullptr;
  if (recorder) {
    const auto r = recorder->close();
    recording = json{{"file", record_options->file.string()},
                     {"messages", r.messages},
                     {"topics", r.topics},
                     {"payload_bytes", r.payload_bytes},
                     {"file_bytes", r.file_bytes}};
  }

  json components = json::object();
  json metrics = json::object();
  for (const Component* c : board.order()) {
    components[c->name()] = component_summary(*c);
    const json report = c->report();
    if (report.contains("metrics") && report["metrics"].is_object()) metrics.update(report["metrics"]);
  }
  const double total_wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  json summary{{"scenario", scenario.path},
               {"description", scenario.description},
               {"seed", scenario.seed},
               {"duration_s", scenario.duration_s},
               {"sim_time_s", ns_to_seconds(run.sim_time)},
               {"wall_time_s", run.wall_seconds},
               {"total_wall_time_s", total_wall},
               {"real_time_factor", run.real_time_factor()},
               {"realtime_pacing", scenario.realtime_factor},
               {"stopped_by", run.stopped_by},
               {"instants", run.instants},
               {"peak_rss_mib", peak_rss_mib()},
               {"vtb_version", std::string(version())},
               {"git_revision", std::string(git_revision())},
               {"overrides", options.sets},
               {"replay_of", options.replay_path.empty() ? json(nullptr) : json(options.replay_path)},
               {"replaced_by_recording", replaced},
               {"recording", recording},
               {"ideal", options.ideal},
               {"threads", options.threads},
               {"components", components},
               {"metrics", metrics}};
  write_json(options.out_dir / "summary.json", summary);
  write_report_files(options.out_dir, summary, trace.trace(), resources, board_graph(board, registry));
  return summary;
}

}  // namespace vtb::app
