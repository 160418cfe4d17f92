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
                      BadCase{"unknown_key.yaml", 3, "did you mean 'duration'?"}),
    [](const auto& param_info) {
      std::string name = param_info.param.file;
      return name.substr(0, name.find('.'));
    });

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
  EXPECT_NE(plot.output.find("laser_front.scan vs laser_limits.out"), std::string::npos) << plot.output;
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
