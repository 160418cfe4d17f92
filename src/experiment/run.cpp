#include "vtb/experiment/run.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>

#include "vtb/board/board.hpp"
#include "vtb/board/graph.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/input_file.hpp"
#include "vtb/core/output_path.hpp"
#include "vtb/core/version.hpp"
#include "vtb/errors/register.hpp"
#include "vtb/experiment/report.hpp"
#include "vtb/experiment/run_trace.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/record/playback.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/world/world.hpp"

namespace vtb::experiment {

using nlohmann::json;
namespace fs = std::filesystem;

void RunOptions::validate() const {
  if (scenario_path.empty()) throw InputError("the run needs a scenario file");
  if (duration_s && !(*duration_s > 0.0 && std::isfinite(*duration_s))) {
    throw InputError(fmt::format("the duration must be a finite number of seconds greater than 0, not {}", *duration_s));
  }
  // The scenario parser's limit (sim time is int64 ns; a replay may start at a Unix time in ns).
  if (duration_s && *duration_s > 1e9) {
    throw InputError(fmt::format("the duration must be at most 1e9 s (about 31 years of sim time), not {}", *duration_s));
  }
  if (realtime_factor && !(*realtime_factor >= 0.0 && std::isfinite(*realtime_factor))) {
    throw InputError(fmt::format("the real-time factor must be a finite number >= 0 (0 = as fast as possible), not {}",
                                 *realtime_factor));
  }
}

namespace {

/// The scenario file with the options' overrides applied.
Scenario load_with_overrides(const RunOptions& options, const Registry& registry) {
  Scenario scenario = load_scenario(options.scenario_path.string());
  if (options.seed) scenario.seed = *options.seed;
  if (options.duration_s) scenario.duration_s = *options.duration_s;
  if (options.realtime_factor) scenario.realtime_factor = *options.realtime_factor;
  for (const auto& s : options.sets) add_override(scenario, s);
  if (options.ideal) disable_error_models(scenario, registry);
  return scenario;
}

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

void write_json(const fs::path& path, const json& j) {
  std::string text = j.dump(2);
  text += '\n';
  write_output_file(path, text, "summary");
}

/// How summary.json names a file the run wrote: relative to the run directory when it is inside
/// (a copied or moved run directory stays whole), else absolute.
fs::path path_in_run_dir(const fs::path& file, const fs::path& run_dir) {
  std::error_code ec;
  const fs::path abs_file = fs::weakly_canonical(fs::absolute(file), ec);
  const fs::path abs_dir = fs::weakly_canonical(fs::absolute(run_dir), ec);
  const fs::path rel = abs_file.lexically_relative(abs_dir);
  if (!rel.empty() && *rel.begin() != "..") return rel;
  return abs_file;
}

/// report.html beside summary.json (from the trace the run streamed to trace.tsv).
void write_report_files(const fs::path& dir, const json& summary, const RunTrace& trace, const Resources& resources,
                        BoardGraph network) {
  ReportInputs in;
  in.network = std::move(network);
  in.summary = summary;
  in.trace = &trace;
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
  if (world) in.terrain = render_terrain(*world);
  for (const TraceSnapshot& snap : trace.snapshots) {
    std::ifstream file(dir / snap.file, std::ios::binary);
    const std::vector<std::uint8_t> jpeg((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    if (!file.bad() && !jpeg.empty()) in.stereo.push_back({fmt::format("{} at {:.1f} s", snap.component, snap.t_s), jpeg});
  }
  write_report(dir / "report.html", in);
}

}  // namespace

struct PreparedRun::State {
  CommandInputs inputs;  // the run's inputs, none of an earlier command's (first: cleared first)
  RunOptions options;
  std::chrono::steady_clock::time_point wall_start = std::chrono::steady_clock::now();
  std::optional<tbb::global_control> thread_limit;
  Resources resources;
  SchedulerOptions sched;
  std::vector<std::string> replaced;
  std::unique_ptr<Board> board;
  std::optional<record::RecordOptions> record_options;
  bool executed = false;
};

PreparedRun::PreparedRun(const RunOptions& options, const Registry& registry) : state_(std::make_unique<State>()) {
  State& s = *state_;
  options.validate();
  s.options = options;
  if (options.threads > 0) s.thread_limit.emplace(tbb::global_control::max_allowed_parallelism, options.threads);
  // The scenario, the replayed recording and every file the sections read (maps, DEMs) note
  // themselves as inputs as they are opened (input_file.hpp), so no output of the run can replace them.
  Scenario scenario = load_with_overrides(options, registry);
  s.resources.put(std::shared_ptr<const Registry>(&registry, [](const Registry*) {}));  // for playback
  const bool replay = !options.replay_path.empty();
  if (replay) {
    s.resources.put(std::shared_ptr<const Attachments>(
        std::make_shared<const record::RecordingAttachments>(options.replay_path)));
  }
  apply_sections(registry, scenario, s.resources);

  s.sched.duration = seconds_to_ns(scenario.duration_s);
  s.sched.realtime_factor = scenario.realtime_factor;
  if (replay) {
    s.replaced = record::apply_replay(scenario, options.replay_path.string(), registry);
    record::RecordingReader reader(options.replay_path, registry);
    const auto run = reader.metadata("vtb.run");
    const auto it = run.find("sim_start_ns");
    s.sched.start_time = it != run.end() ? std::stoll(it->second) : reader.start_time();
    if (!options.duration_s) s.sched.duration = reader.end_time() - s.sched.start_time;
  }
  s.sched.validate();
  s.board = std::make_unique<Board>(std::move(scenario), registry, &s.resources);

  if (!options.out_dir.empty()) {
    check_output_directory(options.out_dir);
    for (const char* name : {"summary.json", "report.html", TraceCollector::kMetricsFile, TraceCollector::kTraceFile}) check_output_file(options.out_dir / name);
  }
  if (const auto* from_section = s.resources.find<record::RecordOptions>()) s.record_options = *from_section;
  if (!options.record_path.empty()) {
    // --record FILE records every output at full rate (the record section's selection is for
    // the scenario's own recording).
    s.record_options.emplace();
    s.record_options->file = options.record_path;
  } else if (s.record_options && s.record_options->file.is_relative() && !options.out_dir.empty()) {
    s.record_options->file = options.out_dir / s.record_options->file;
  }
  if (s.record_options) {
    record::check_selection(*s.board, *s.record_options);
    if (!options.out_dir.empty() || s.record_options->file.is_absolute() || !options.record_path.empty()) {
      check_output_file(s.record_options->file, "recording");
    }
  }
}

PreparedRun::~PreparedRun() = default;

const Scenario& PreparedRun::scenario() const { return state_->board->scenario(); }
const Board& PreparedRun::board() const { return *state_->board; }
double PreparedRun::duration_s() const { return ns_to_seconds(state_->sched.duration); }

namespace {

/// Removes, on destruction unless kept, the output directory that a run made when it is empty.
class MadeOutputs {
 public:
  MadeOutputs(fs::path out_dir, bool dir_existed) : out_dir_(std::move(out_dir)), dir_existed_(dir_existed) {}
  MadeOutputs(const MadeOutputs&) = delete;
  MadeOutputs& operator=(const MadeOutputs&) = delete;
  ~MadeOutputs() {
    if (keep_) return;
    std::error_code ec;
    if (!dir_existed_ && fs::is_empty(out_dir_, ec)) fs::remove(out_dir_, ec);
  }
  void keep() { keep_ = true; }

 private:
  fs::path out_dir_;
  bool dir_existed_;
  bool keep_ = false;
};

}  // namespace

json PreparedRun::execute() {
  State& s = *state_;
  if (s.executed) throw RuntimeError("a prepared run runs once");
  s.executed = true;
  const RunOptions& options = s.options;
  if (options.out_dir.empty()) throw InputError("the run needs an output directory");
  Board& board = *s.board;

  std::error_code ec;
  MadeOutputs made(options.out_dir, fs::exists(options.out_dir, ec));
  make_output_directory(options.out_dir);
  std::unique_ptr<record::Recorder> recorder;
  if (s.record_options) {
    recorder = std::make_unique<record::Recorder>(
        board, *s.record_options,
        json{{"sim_start_ns", std::to_string(s.sched.start_time)},
             {"duration_s", std::to_string(ns_to_seconds(s.sched.duration))},
             {"replay_of", options.replay_path.string()}});
  }

  SchedulerOptions sched = s.sched;
  const double total_s = ns_to_seconds(sched.duration);
  if (options.on_progress) {
    sched.progress = [&](TimeNs sim, double wall) { options.on_progress(RunProgress{ns_to_seconds(sim), total_s, wall, false}); };
  }
  TraceOptions trace_options;
  trace_options.snapshot_interval_s = std::max(1.0, total_s / static_cast<double>(trace_options.max_snapshots));
  TraceCollector trace(board, sched.start_time, options.out_dir, trace_options);
  Scheduler scheduler(board, sched);
  RunSummary run;
  try {
    run = scheduler.run();
  } catch (...) {
    for (const auto& kept : trace.abandon()) {
      made.keep();
      if (options.on_note) options.on_note(fmt::format("the failed run's {} up to the failure is kept as {}", kept.what, kept.file.string()));
    }
    // Keep a partial recording of a run that got going (for `vtb log info`) under its temporary
    // name: the destination keeps what it held. A run that failed before anything was recorded
    // leaves nothing behind.
    if (recorder) {
      std::optional<fs::path> kept;
      try {
        kept = recorder->close_partial();
      } catch (...) {
        // The run's own failure is the error to report; the partial recording stays as it is.
      }
      if (kept) {
        made.keep();
        if (options.on_note) {
          options.on_note(fmt::format("the partial recording of the failed run is kept as {} (`vtb log info` reads it; "
                                      "{} was left as it was)",
                                      kept->string(), s.record_options->file.string()));
        }
      }
    }
    throw;
  }
  if (options.on_progress) options.on_progress(RunProgress{ns_to_seconds(run.sim_time), total_s, run.wall_seconds, true});
  json recording = nullptr;
  if (recorder) {
    const auto r = recorder->close();
    recording = json{{"file", path_in_run_dir(s.record_options->file, options.out_dir).string()},
                     {"messages", r.messages},
                     {"topics", r.topics},
                     {"payload_bytes", r.payload_bytes},
                     {"file_bytes", r.file_bytes}};
  }
  trace.finish();
  made.keep();

  json components = json::object();
  json metrics = json::object();
  for (const Component* c : board.order()) {
    components[c->name()] = component_summary(*c);
    const json report = c->report();
    if (report.contains("metrics") && report["metrics"].is_object()) metrics.update(report["metrics"]);
  }
  const Scenario& scenario = board.scenario();
  const double total_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.wall_start).count();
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
               {"replay_of", options.replay_path.empty() ? json(nullptr) : json(options.replay_path.string())},
               {"replaced_by_recording", s.replaced},
               {"recording", recording},
               {"ideal", options.ideal},
               {"threads", options.threads},
               {"components", components},
               {"metrics", metrics}};
  write_json(options.out_dir / "summary.json", summary);
  const RunTrace report_trace = read_trace(options.out_dir / TraceCollector::kTraceFile);
  write_report_files(options.out_dir, summary, report_trace, s.resources, board_graph(*s.board, *s.resources.find<Registry>()));
  return summary;
}

json run(const RunOptions& options, const Registry& registry) { return PreparedRun(options, registry).execute(); }

}  // namespace vtb::experiment
