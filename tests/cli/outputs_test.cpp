// No command destroys an input (issue #20): outputs that are inputs are refused with exit status
// 2 before anything is written, outputs appear under their names only when complete, and a killed
// run leaves its recording, trace and metrics up to the kill under temporary names.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "../support/run_vtb.hpp"
#include "vtb/experiment/report.hpp"
#include "vtb/experiment/run_trace.hpp"

namespace {

namespace fs = std::filesystem;

using vtb::test::Result;
using vtb::test::scratch;
using vtb::test::vtb;

std::string scenario(const std::string& name) { return std::string(VTB_SOURCE_DIR) + "/scenarios/" + name; }

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::size_t lines_of(const fs::path& p) {
  const std::string text = slurp(p);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Outputs, RunRefusesToRecordOntoItsScenario) {
  // `vtb run S.yaml --record S.yaml` exited 0 and overwrote the scenario with MCAP bytes.
  const fs::path dir = scratch("outputs-scenario", true);
  fs::copy_file(scenario("board-demo.yaml"), dir / "S.yaml");
  const std::string before = slurp(dir / "S.yaml");
  fs::create_directories(dir / "sub");
  fs::create_symlink(dir / "S.yaml", dir / "link.yaml");
  for (const std::string out : {"S.yaml", "sub/../S.yaml", "link.yaml"}) {
    const Result r = vtb("run " + (dir / "S.yaml").string() + " --quiet --duration 1 --out " + (dir / "o").string() +
                         " --record " + (dir / out).string());
    EXPECT_EQ(r.status, 2) << out << ": " << r.output;
    EXPECT_NE(r.output.find("it is an input of this command"), std::string::npos) << r.output;
    EXPECT_EQ(slurp(dir / "S.yaml"), before) << out;
    EXPECT_FALSE(fs::exists(dir / "o" / "summary.json")) << "refused before running";
  }
}

TEST(Outputs, ReplayRefusesToRecordOntoItsRecording) {
  // `vtb replay r1.mcap --scenario S --record r1.mcap` turned a recording into an empty one.
  const fs::path dir = scratch("outputs-replay", true);
  const fs::path rec = dir / "r1.mcap";
  ASSERT_EQ(vtb("run " + scenario("board-demo.yaml") + " --quiet --duration 2 --out " + (dir / "run").string() +
                " --record " + rec.string()).status, 0);
  const std::string before = slurp(rec);
  ASSERT_GT(before.size(), 1000U);
  const Result r = vtb("replay " + rec.string() + " --scenario " + scenario("board-demo.yaml") + " --quiet --out " +
                       (dir / "replay").string() + " --record " + rec.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("it is an input of this command"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(rec), before);
}

TEST(Outputs, AKilledRunLeavesItsRecordingTraceAndMetricsAndTheOldFileUntouched) {
  const fs::path dir = scratch("outputs-killed", true);
  const fs::path out = dir / "run";
  const fs::path rec = dir / "r.mcap";
  std::ofstream(rec) << "a recording the user keeps";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string scen = scenario("forest.yaml");
    ::execl(VTB_EXECUTABLE, VTB_EXECUTABLE, "run", scen.c_str(), "--quiet", "--duration", "200", "--realtime", "10",
            "--out", out.c_str(), "--record", rec.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const std::string suffix = ".partial-" + std::to_string(pid);
  const fs::path metrics = out / ("metrics.csv" + suffix);
  // Wait (at most 120 s) until the run has written some rows, then kill it without warning.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < deadline && !(fs::exists(metrics) && lines_of(metrics) > 20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(fs::exists(metrics)) << "the metrics up to the kill";
  EXPECT_GT(lines_of(metrics), 20U);
  EXPECT_GT(lines_of(out / ("trace.tsv" + suffix)), 20U);
  EXPECT_FALSE(fs::exists(out / "metrics.csv")) << "only complete files carry their names";
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_EQ(slurp(rec), "a recording the user keeps");
  const fs::path partial = dir / ("r.mcap" + suffix);
  ASSERT_TRUE(fs::exists(partial));
  const Result recovered = vtb("log recover " + partial.string() + " " + (dir / "recovered.mcap").string());
  EXPECT_EQ(recovered.status, 0) << recovered.output;
}

TEST(Outputs, AFinishedRunsStreamedMetricsAreTheRowsOfItsTrace) {
  // metrics.csv is written while the run goes, each row as soon as the truth covers the
  // estimate; the whole trace read back afterwards gives the same table byte for byte.
  const fs::path out = scratch("outputs-finished");
  const Result r = vtb("run " + scenario("forest.yaml") + " --quiet --duration 20 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_GT(lines_of(out / "metrics.csv"), 100U);
  const fs::path batch = out.parent_path() / "outputs-finished-batch.csv";
  vtb::experiment::write_metrics_csv(batch, vtb::experiment::read_trace(out / "trace.tsv"));
  EXPECT_EQ(slurp(out / "metrics.csv"), slurp(batch));
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_EQ(e.path().string().find(".partial-"), std::string::npos) << e.path() << " left behind";
  }
}

TEST(Outputs, PlotScanOfACopiedRunDirectoryReadsItsOwnRecording) {
  // summary.json named the recording by the path the run wrote it to: a copied run directory
  // silently plotted the original's recording (here: damaged after the copy).
  const fs::path a = scratch("outputs-plot-a");
  const fs::path b = scratch("outputs-plot-b");
  ASSERT_EQ(vtb("run " + scenario("mars-traverse.yaml") + " --quiet --duration 3 --out " + a.string()).status, 0);
  const auto summary = nlohmann::json::parse(slurp(a / "summary.json"));
  EXPECT_EQ(summary["recording"]["file"], "recording.mcap") << "relative to the run directory";
  fs::copy(a, b, fs::copy_options::recursive);
  std::ofstream(a / "recording.mcap", std::ios::trunc) << "not a recording any more";
  const Result plot = vtb("plot-scan " + b.string() + " -o " + (b / "scan.png").string() + " --time 1");
  EXPECT_EQ(plot.status, 0) << plot.output;
  EXPECT_TRUE(fs::exists(b / "scan.png"));
}

}  // namespace
