// experiment::run on small scenarios of util.* components: the summary, the files it writes, the
// checks it makes before anything is written, and a replay of its own recording.

#include "vtb/experiment/run.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>

#include "vtb/board/board.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/record/recording.hpp"

namespace vtb::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const Registry& registry() {
  static const Registry r = [] {
    Registry registry;
    register_board_types(registry);
    record::register_record_types(registry);
    return registry;
  }();
  return r;
}

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("vtb-run-test-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// A random walk through a gain into a sum with a constant; `record` is the record section.
fs::path write_scenario(const fs::path& dir, const std::string& record) {
  const fs::path path = dir / "demo.yaml";
  std::ofstream(path) << "seed: 5\nduration: 2\ncomponents:\n"
                         "  - {name: walk, type: util.random_walk, params: {sigma: 0.2, rate_hz: 50}}\n"
                         "  - {name: gain, type: util.gain, params: {gain: 2.0}}\n"
                         "  - {name: offset, type: util.constant, params: {value: 1.5, rate_hz: 2}}\n"
                         "  - {name: sum, type: util.sum}\n"
                         "connections:\n  - walk.out -> gain.in\n  - gain.out -> sum.a\n  - offset.out -> sum.b\n"
                      << record;
  return path;
}

TEST(ExperimentRun, RunsTheScenarioAndWritesSummaryReportAndRecording) {
  const fs::path dir = scratch("basic");
  RunOptions options;
  options.scenario_path = write_scenario(dir, "record: {file: rec.mcap, topics: [sum.out, \"walk.*\"]}\n");
  options.out_dir = dir / "out" / "nested";
  options.seed = 9;
  options.sets = {"gain.gain=3"};
  int reports = 0;
  bool finished = false;
  options.on_progress = [&](const RunProgress& p) {
    ++reports;
    EXPECT_DOUBLE_EQ(p.total_s, 2.0);
    finished = p.finished;
  };
  const json summary = run(options, registry());
  EXPECT_EQ(summary["seed"], 9);
  EXPECT_DOUBLE_EQ(summary["sim_time_s"].get<double>(), 2.0);
  EXPECT_EQ(summary["components"]["gain"]["params"]["gain"], 3.0);
  EXPECT_EQ(summary["components"]["walk"]["published"], 101);  // 50 Hz for 2 s, both ends
  EXPECT_EQ(summary["overrides"], json::array({"gain.gain=3"}));
  EXPECT_GE(reports, 1);
  EXPECT_TRUE(finished) << "the last progress report says the run finished";
  for (const char* file : {"summary.json", "report.html", "metrics.csv", "rec.mcap"}) {
    EXPECT_TRUE(fs::exists(options.out_dir / file)) << file;
  }
  EXPECT_EQ(json::parse(std::ifstream(options.out_dir / "summary.json"))["seed"], 9);
  // The record section's selection: sum.out and every output of walk, nothing else.
  record::RecordingReader reader(options.out_dir / "rec.mcap", registry());
  std::vector<std::string> topics;
  for (const auto& t : reader.topics()) topics.push_back(t.topic);
  EXPECT_EQ(topics, (std::vector<std::string>{"walk.out", "sum.out"}));
  EXPECT_EQ(summary["recording"]["messages"], 101 + 101);
}

TEST(ExperimentRun, PreparingChecksEverythingAndWritesNothing) {
  const fs::path dir = scratch("prepare");
  RunOptions options;
  options.scenario_path = write_scenario(dir, "record:\n  file: rec.mcap\n  topics: [sum.out, walk.bogus]\n");
  options.out_dir = dir / "out";
  try {
    const PreparedRun prepared(options, registry());
    FAIL() << "a record.topics entry that names no output must fail the preparation";
  } catch (const InputError& e) {
    ASSERT_TRUE(e.where().has_value());
    EXPECT_EQ(e.where()->file, options.scenario_path.string());
    EXPECT_EQ(e.where()->line, 14);    // "  topics: [sum.out, walk.bogus]", the scenario's last line
    EXPECT_EQ(e.where()->column, 21);  // at walk.bogus
    EXPECT_NE(std::string(e.what()).find("walk.bogus"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("did you mean 'walk.out'?"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(options.out_dir)) << "no half-made output";
  // A good scenario prepares without writing anything either; execute() then writes.
  options.scenario_path = write_scenario(dir, "record: {file: rec.mcap}\n");
  PreparedRun prepared(options, registry());
  EXPECT_DOUBLE_EQ(prepared.duration_s(), 2.0);
  EXPECT_NE(prepared.board().find("sum"), nullptr);
  EXPECT_FALSE(fs::exists(options.out_dir));
  (void)prepared.execute();
  EXPECT_TRUE(fs::exists(options.out_dir / "rec.mcap"));
  EXPECT_THROW((void)prepared.execute(), RuntimeError) << "a prepared run runs once";
}

TEST(ExperimentRun, BadOptionsAndOutputPathsAreInputErrors) {
  const fs::path dir = scratch("options");
  RunOptions options;
  options.scenario_path = write_scenario(dir, "");
  options.out_dir = dir / "out";
  for (const double bad : {0.0, -1.0, 1e10, std::numeric_limits<double>::infinity(), std::nan("")}) {  // 1e10: issue #20
    options.duration_s = bad;
    EXPECT_THROW(options.validate(), InputError) << bad;
  }
  options.duration_s.reset();
  std::ofstream(dir / "a-file") << "x";
  options.out_dir = dir / "a-file";
  EXPECT_THROW((void)run(options, registry()), InputError) << "the output directory is a file";
  options.out_dir = dir / "a-file" / "below";
  EXPECT_THROW((void)run(options, registry()), InputError) << "a file in the way of the output directory";
  options.out_dir = dir / "out";
  options.record_path = dir;  // a directory, not a file
  EXPECT_THROW((void)run(options, registry()), InputError);
  EXPECT_FALSE(fs::exists(dir / "out"));
  options.scenario_path = dir;
  try {
    (void)run(options, registry());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("directory"), std::string::npos) << e.what();
  }
}

TEST(ExperimentRun, ReplayOfItsOwnRecordingKeepsTheTopicNamesOfTheRecordSection) {
  const fs::path dir = scratch("replay");
  // The original: walk and offset are the sources; the record section names their topics.
  const fs::path scenario = write_scenario(dir, "record: {file: rec.mcap, topics: [walk.out, offset.out, sum.out]}\n");
  RunOptions original;
  original.scenario_path = scenario;
  original.out_dir = dir / "original";
  (void)run(original, registry());
  // The chain without its sources: walk and offset come from the recording.
  const fs::path chain = dir / "chain.yaml";
  std::ofstream(chain) << "seed: 5\nduration: 2\ncomponents:\n"
                          "  - {name: gain, type: util.gain, params: {gain: 2.0}}\n"
                          "  - {name: sum, type: util.sum}\n"
                          "connections:\n  - walk.out -> gain.in\n  - gain.out -> sum.a\n  - offset.out -> sum.b\n"
                          "record: {file: rec.mcap, topics: [walk.out, offset.out, sum.out]}\n";
  RunOptions replay;
  replay.scenario_path = chain;
  replay.replay_path = original.out_dir / "rec.mcap";
  replay.out_dir = dir / "replay";
  const json summary = run(replay, registry());
  EXPECT_EQ(summary["components"]["replay"]["type"], "playback.mcap");
  // The replay's recording has the original's topic names, and the same messages on them.
  auto messages = [&](const fs::path& file) {
    record::RecordingReader reader(file, registry());
    std::map<std::string, std::vector<std::string>> by_topic;
    auto cursor = reader.samples();
    while (auto s = cursor.next()) {
      by_topic[reader.topics()[s->topic].topic].push_back(std::to_string(s->sample.stamp) + " " + s->sample.to_json().dump());
    }
    return by_topic;
  };
  const auto a = messages(original.out_dir / "rec.mcap");
  const auto b = messages(replay.out_dir / "rec.mcap");
  EXPECT_EQ(a, b);
  EXPECT_EQ(b.size(), 3U);
}

}  // namespace
}  // namespace vtb::experiment
