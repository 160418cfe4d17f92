// The `vtb` command end to end: exit statuses, messages naming file:line, summary.json, docs.

#include <gtest/gtest.h>

#include "../support/run_vtb.hpp"
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using vtb::test::Result;
using vtb::test::scratch;
using vtb::test::vtb;

std::string fixture(const std::string& name) { return std::string(VTB_SOURCE_DIR) + "/tests/fixtures/" + name; }


struct BadCase {
  const char* file;
  int line;
  const char* needle;
};

class BadScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScenario, ExitsWithStatus2AndNamesTheLineWithoutRunning) {
  const BadCase c = GetParam();
  const fs::path out = scratch(std::string("bad-") + c.file);
  const Result r = vtb("run " + fixture(std::string("bad/") + c.file) + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(std::string(c.file) + ":" + std::to_string(c.line) + ":"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(c.needle), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one clear message:\n" << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json")) << "no partial run";
  // validate gives the same verdict.
  const Result v = vtb("validate " + fixture(std::string("bad/") + c.file));
  EXPECT_EQ(v.status, 2) << v.output;
}

INSTANTIATE_TEST_SUITE_P(
    Cli, BadScenario,
    ::testing::Values(BadCase{"syntax.yaml", 5, "YAML syntax error"}, BadCase{"wrong_type.yaml", 7, "expects a number"},
                      BadCase{"unknown_type.yaml", 5, "did you mean 'util.random_walk'?"},
                      BadCase{"negative_duration.yaml", 2, "positive"},
                      BadCase{"negative_rate.yaml", 6, "outside its valid range"},
                      BadCase{"missing_param.yaml", 4, "needs the parameter 'threshold'"},
                      BadCase{"cycle.yaml", 10, "trigger cycle"},
                      BadCase{"unknown_port.yaml", 9, "did you mean 'in'?"},
                      BadCase{"unknown_key.yaml", 3, "did you mean 'duration'?"},
                      BadCase{"record_unknown_topic.yaml", 12, "record.topics: no output 'g.bogus' on the board"}),
    [](const auto& param_info) {
      std::string name = param_info.param.file;
      return name.substr(0, name.find('.'));
    });

TEST(Cli, AFailedStartLeavesNoOutput) {
  // The recording's selection is checked with the rest of the scenario, before anything is
  // written: no recording, no summary, not even the output directory.
  const fs::path out = scratch("failed-start");
  const Result r = vtb("run " + fixture("bad/record_unknown_topic.yaml") + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("record_unknown_topic.yaml:12:22: error: record.topics: no output 'g.bogus'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(out)) << "no half-made output";
  const Result v = vtb("validate " + fixture("bad/record_unknown_topic.yaml"));
  EXPECT_EQ(v.status, 2) << v.output;
  EXPECT_NE(v.output.find("record_unknown_topic.yaml:12:22:"), std::string::npos) << v.output;
}

TEST(Cli, MissingFileIsBadInput) {
  const Result r = vtb("run /nonexistent/scenario.yaml --quiet");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/scenario.yaml"), std::string::npos) << r.output;
}

TEST(Cli, BadUsageIsStatus2) {
  EXPECT_EQ(vtb("").status, 2);
  EXPECT_EQ(vtb("frobnicate").status, 2);
  EXPECT_EQ(vtb("run").status, 2);
  EXPECT_EQ(vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --duration abc").status, 2);
  const Result bad_set = vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --quiet --set gain.gian=2");
  EXPECT_EQ(bad_set.status, 2) << bad_set.output;
  EXPECT_NE(bad_set.output.find("did you mean 'gain'?"), std::string::npos) << bad_set.output;
}

TEST(Cli, HelpAndVersion) {
  const Result version = vtb("--version");
  EXPECT_EQ(version.status, 0);
  EXPECT_EQ(version.output.rfind("vtb ", 0), 0u) << version.output;
  for (const char* cmd : {"run", "validate", "components"}) {
    const Result help = vtb(std::string(cmd) + " --help");
    EXPECT_EQ(help.status, 0) << cmd;
    EXPECT_NE(help.output.find("Usage"), std::string::npos) << help.output;
  }
}

TEST(Cli, HelpAndUnknownCommandsSayWhatIsWrong) {
  const Result help = vtb("help");
  EXPECT_EQ(help.status, 0) << help.output;
  EXPECT_NE(help.output.find("Usage"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("replay"), std::string::npos) << help.output;
  const Result help_run = vtb("help run");
  EXPECT_EQ(help_run.status, 0) << help_run.output;
  EXPECT_NE(help_run.output.find("--duration"), std::string::npos) << help_run.output;
  EXPECT_EQ(vtb("help log cat").status, 0);
  for (const char* args : {"help", "help run", "frobnicate", "--frob", "", "log", "log frob", "run x --frob", "help frob"}) {
    const Result r = vtb(args);
    EXPECT_EQ(r.output.find("A subcommand is required"), std::string::npos) << args << ":\n" << r.output;
  }
  const Result unknown = vtb("frobnicate");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.output.find("unknown command 'frobnicate'"), std::string::npos) << unknown.output;
  EXPECT_NE(unknown.output.find("  validate"), std::string::npos) << "the commands are listed:\n" << unknown.output;
  const Result typo = vtb("replya");
  EXPECT_NE(typo.output.find("did you mean 'replay'?"), std::string::npos) << typo.output;
  const Result flag = vtb("--frob");
  EXPECT_EQ(flag.status, 2);
  EXPECT_NE(flag.output.find("unknown option '--frob'"), std::string::npos) << flag.output;
  const Result nested = vtb("log frob");
  EXPECT_EQ(nested.status, 2);
  EXPECT_NE(nested.output.find("vtb log: unknown command 'frob'"), std::string::npos) << nested.output;
  EXPECT_NE(nested.output.find("recover"), std::string::npos) << nested.output;
  const Result run_flag = vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --frob");
  EXPECT_EQ(run_flag.status, 2);
  EXPECT_NE(run_flag.output.find("--frob"), std::string::npos) << run_flag.output;
}

TEST(Cli, ADirectoryIsNotAScenario) {
  const Result r = vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios --quiet");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("is a directory, not a scenario file"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("empty"), std::string::npos) << r.output;
}

TEST(Cli, SeedsOutside64BitsAndEndlessDurationsAreRejected) {
  const std::string demo = "run " + std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --quiet --duration 1 --out " +
                           scratch("seeds").string();
  for (const char* seed : {"-1", "18446744073709551616", "99999999999999999999999", "1.5", "0x10"}) {
    const Result r = vtb(demo + " --seed " + seed);
    EXPECT_EQ(r.status, 2) << seed << ": " << r.output;
    EXPECT_NE(r.output.find("--seed"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("18446744073709551615"), std::string::npos) << "the valid range:\n" << r.output;
  }
  EXPECT_EQ(vtb(demo + " --seed 18446744073709551615").status, 0);
  const Result world = vtb("world export " + std::string(VTB_SOURCE_DIR) + "/scenarios/forest.yaml -o " +
                           (scratch("seeds-world") / "x.csv").string() + " --seed -3");
  EXPECT_EQ(world.status, 2) << world.output;
  for (const char* duration : {"inf", "nan", "-2", "0"}) {
    const Result r = vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --quiet --duration " + duration);
    EXPECT_EQ(r.status, 2) << duration << ": " << r.output;
    EXPECT_NE(r.output.find("finite number of seconds greater than 0"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("negative"), std::string::npos) << r.output;
  }
}

TEST(Cli, ProgressLinesNameTheirUnitOnce) {
  const Result r = vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --duration 5 --out " +
                       scratch("progress").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("run board-demo: done (5.0 of 5.0 sim s) in "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("s sim s"), std::string::npos) << r.output;
}

TEST(Cli, OutputPathsFollowOneRule) {
  // Parent folders are created; a path that cannot be used is bad input (exit status 2), for
  // every command that writes.
  const fs::path dir = scratch("output-paths", true);
  const std::string demo = std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml";
  const std::string forest = std::string(VTB_SOURCE_DIR) + "/scenarios/forest.yaml";
  std::ofstream(dir / "a-file") << "x";
  const Result record_dir = vtb("run " + demo + " -q --duration 1 --out " + (dir / "o1").string() + " --record " + dir.string());
  EXPECT_EQ(record_dir.status, 2) << record_dir.output;
  EXPECT_NE(record_dir.output.find("is a directory"), std::string::npos) << record_dir.output;
  const Result out_file = vtb("run " + demo + " -q --duration 1 --out " + (dir / "a-file").string());
  EXPECT_EQ(out_file.status, 2) << out_file.output;
  const Result below_file = vtb("world export " + forest + " -o " + (dir / "a-file" / "x.csv").string());
  EXPECT_EQ(below_file.status, 2) << below_file.output;
  const Result recover_dir = vtb("log recover " + (dir / "none.mcap").string() + " " + dir.string());
  EXPECT_EQ(recover_dir.status, 2) << recover_dir.output;
  // Missing folders are made.
  const Result record_new = vtb("run " + demo + " -q --duration 1 --out " + (dir / "o2").string() + " --record " +
                                (dir / "new" / "deeper" / "r.mcap").string());
  EXPECT_EQ(record_new.status, 0) << record_new.output;
  EXPECT_TRUE(fs::exists(dir / "new" / "deeper" / "r.mcap"));
  const Result export_new = vtb("world export " + forest + " -o " + (dir / "made" / "for" / "x.csv").string());
  EXPECT_EQ(export_new.status, 0) << export_new.output;
  EXPECT_TRUE(fs::exists(dir / "made" / "for" / "x.csv"));
}

TEST(Cli, RunWritesSummaryWithOverrides) {
  const fs::path out = scratch("board-demo");
  const Result r = vtb("run " + std::string(VTB_SOURCE_DIR) +
                       "/scenarios/board-demo.yaml --out " + out.string() +
                       " --seed 11 --duration 5 --set gain.gain=4 --set walk.sigma=0.2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("run board-demo: done"), std::string::npos) << "plain progress lines when not on a terminal";
  std::ifstream in(out / "summary.json");
  ASSERT_TRUE(in.good());
  const auto s = nlohmann::json::parse(in);
  for (const char* key : {"scenario", "seed", "sim_time_s", "wall_time_s", "real_time_factor", "components", "metrics"}) {
    EXPECT_TRUE(s.contains(key)) << key;
  }
  EXPECT_EQ(s["seed"], 11);
  EXPECT_DOUBLE_EQ(s["sim_time_s"].get<double>(), 5.0);
  EXPECT_EQ(s["components"]["gain"]["params"]["gain"], 4.0);
  EXPECT_EQ(s["components"]["walk"]["published"], 251);  // 50 Hz for 5 s, both ends included
  EXPECT_EQ(s["components"]["count"]["dropped"], 0);
  EXPECT_TRUE(s["components"]["walk"].contains("time_s"));
}

TEST(Cli, SameSeedSameSummaryValues) {
  const fs::path a = scratch("seed-a");
  const fs::path b = scratch("seed-b");
  const std::string scenario = std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --quiet --duration 5";
  ASSERT_EQ(vtb("run " + scenario + " --out " + a.string()).status, 0);
  ASSERT_EQ(vtb("run " + scenario + " --out " + b.string()).status, 0);
  const auto ja = nlohmann::json::parse(std::ifstream(a / "summary.json"));
  const auto jb = nlohmann::json::parse(std::ifstream(b / "summary.json"));
  EXPECT_EQ(ja["components"]["count"]["report"], jb["components"]["count"]["report"]);
}

TEST(Cli, ComponentReferenceIsUpToDate) {
  const Result r = vtb("components --markdown");
  ASSERT_EQ(r.status, 0);
  std::ifstream in(std::string(VTB_SOURCE_DIR) + "/docs/components.md");
  std::stringstream committed;
  committed << in.rdbuf();
  EXPECT_EQ(r.output, committed.str()) << "docs/components.md is stale: run `make docs` and commit it";
}

TEST(Cli, ComponentsListsAndDescribes) {
  const Result list = vtb("components");
  EXPECT_EQ(list.status, 0);
  EXPECT_NE(list.output.find("util.gain"), std::string::npos);
  const Result one = vtb("components util.gain");
  EXPECT_EQ(one.status, 0);
  EXPECT_NE(one.output.find("runtime"), std::string::npos) << one.output;
  const Result unknown = vtb("components util.gian");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.output.find("did you mean 'util.gain'?"), std::string::npos) << unknown.output;
}

}  // namespace

namespace {

TEST(Cli, PlotScanDrawsIdealAndRealisticScansFromTheRecording) {
  const fs::path out = scratch("plot-scan");
  const std::string mars = std::string(VTB_SOURCE_DIR) + "/scenarios/mars-traverse.yaml";
  ASSERT_EQ(vtb("run " + mars + " --quiet --duration 3 --out " + out.string()).status, 0);
  const fs::path png = out / "scan.png";
  const Result plot = vtb("plot-scan " + out.string() + " -o " + png.string() + " --time 1");
  ASSERT_EQ(plot.status, 0) << plot.output;
  EXPECT_NE(plot.output.find("laser_front.scan (ideal) vs laser_limits.out (realistic)"), std::string::npos) << plot.output;
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 5000u);
  std::ifstream f(png, std::ios::binary);
  char magic[8] = {};
  f.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  // A run without a recording: a clear error.
  const fs::path demo = scratch("plot-scan-none");
  ASSERT_EQ(vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios/board-demo.yaml --quiet --out " + demo.string()).status, 0);
  const Result none = vtb("plot-scan " + demo.string() + " -o " + (demo / "x.png").string());
  EXPECT_EQ(none.status, 2) << none.output;
  EXPECT_NE(none.output.find("made no recording"), std::string::npos) << none.output;
}

TEST(Cli, PlotScanFollowsTheErrorChainOfTheFirstLaserAndNamesTheOthers) {
  // Two lasers; the front one feeds an error chain (noise -> limits) and a rock detector.
  const fs::path out = scratch("plot-scan-two");
  ASSERT_EQ(vtb("run " + fixture("two-lasers.yaml") + " --quiet --out " + out.string()).status, 0);
  const Result first = vtb("plot-scan " + out.string() + " -o " + (out / "a.png").string());
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(first.output.find("laser_front.scan (ideal) vs front_limits.out (realistic)"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("other lasers: laser_rear (--component)"), std::string::npos) << first.output;
  const Result rear = vtb("plot-scan " + out.string() + " -o " + (out / "b.png").string() + " --component laser_rear");
  ASSERT_EQ(rear.status, 0) << rear.output;
  EXPECT_NE(rear.output.find("laser_rear.scan (ideal) vs rear_noise.out (realistic)"), std::string::npos) << rear.output;
  EXPECT_NE(rear.output.find("other lasers: laser_front"), std::string::npos) << rear.output;
  const Result middle = vtb("plot-scan " + out.string() + " -o " + (out / "c.png").string() + " --component front_noise");
  ASSERT_EQ(middle.status, 0) << middle.output;
  EXPECT_NE(middle.output.find("laser_front.scan (ideal) vs front_noise.out (realistic)"), std::string::npos) << middle.output;
  const Result unknown = vtb("plot-scan " + out.string() + " -o " + (out / "d.png").string() + " --component rear_nosie");
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("did you mean 'rear_noise'?"), std::string::npos) << unknown.output;
}

TEST(Cli, IdealSwitchesEveryErrorModelOffBitIdentically) {
  const fs::path out = scratch("ideal");
  const std::string mars = std::string(VTB_SOURCE_DIR) + "/scenarios/mars-traverse.yaml";
  ASSERT_EQ(vtb("run " + mars + " --quiet --ideal --duration 2 --out " + out.string()).status, 0);
  const Result ideal = vtb("log cat " + (out / "recording.mcap").string() + " --topic laser_front.scan");
  const Result chain_end = vtb("log cat " + (out / "recording.mcap").string() + " --topic laser_limits.out");
  ASSERT_EQ(ideal.status, 0);
  // Same payloads (the topic names differ in each line, so compare the "data" members).
  auto payloads = [](const std::string& lines) {
    std::vector<std::string> data;
    std::stringstream in(lines);
    for (std::string line; std::getline(in, line);) data.push_back(nlohmann::json::parse(line)["message"]["data"].dump());
    return data;
  };
  const auto a = payloads(ideal.output);
  ASSERT_GE(a.size(), 4u);
  EXPECT_EQ(a, payloads(chain_end.output));
  const auto summary = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_NE(summary["components"]["laser_noise"]["state"].get<std::string>().find("disabled"), std::string::npos);
}

}  // namespace
