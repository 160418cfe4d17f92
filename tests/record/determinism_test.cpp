// Recorded payloads are functions of the scenario and the seed only (../shared/DESIGN.md): for every
// shipped scenario, two runs with one seed and runs with 1 and 2 threads record every output of
// the board with byte-identical `vtb log cat` text. The MRCLAM scenarios replay an imported robot
// (skipped without the data set).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../support/run_vtb.hpp"

namespace {

namespace fs = std::filesystem;
using vtb::test::Result;
using vtb::test::scratch;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// `vtb log cat` of a recording into a file next to it; returns the text.
std::string log_cat(const fs::path& recording) {
  const fs::path text = recording.string() + ".jsonl";
  const Result r = vtb::test::vtb("log cat " + recording.string() + " > " + text.string());
  EXPECT_EQ(r.status, 0) << r.output;
  return slurp(text);
}

// Index of the first differing line, for the failure message.
std::string first_difference(const std::string& a, const std::string& b) {
  std::size_t line = 1, i = 0;
  for (; i < a.size() && i < b.size() && a[i] == b[i]; ++i)
    if (a[i] == '\n') ++line;
  const auto excerpt = [&](const std::string& s) {
    const std::size_t begin = s.rfind('\n', i == 0 ? 0 : i - 1);
    return s.substr(begin == std::string::npos ? 0 : begin + 1, 240);
  };
  return "line " + std::to_string(line) + ":\n  " + excerpt(a) + "\n  " + excerpt(b);
}

// The recordings and their text (~650 MB for all cases) are kept only when they differ, for a look.
void remove_unless_failed(const fs::path& dir) {
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

struct Case {
  std::string scenario;  ///< scenarios/NAME.yaml
  double duration_s;     ///< sim time per run
};

class Determinism : public ::testing::TestWithParam<Case> {};

// Three runs: 1 thread, 2 threads, 2 threads again.
TEST_P(Determinism, SameSeedSameBytesWithOneAndTwoThreads) {
  const Case& c = GetParam();
  const fs::path dir = scratch("determinism-" + c.scenario, true);
  std::vector<std::string> texts;
  for (const char* run : {"t1", "t2", "t2-again"}) {
    const std::string threads = std::string(run).substr(1, 1);
    const fs::path rec = dir / (std::string(run) + ".mcap");
    const Result r = vtb::test::vtb("run " + std::string(VTB_SOURCE_DIR) + "/scenarios/" + c.scenario +
                                    ".yaml -q --duration " + std::to_string(c.duration_s) + " --threads " + threads +
                                    " --out " + (dir / run).string() + " --record " + rec.string());
    ASSERT_EQ(r.status, 0) << r.output;
    texts.push_back(log_cat(rec));
  }
  ASSERT_GT(texts[0].size(), 1000u) << "the recording holds the board's outputs";
  EXPECT_TRUE(texts[0] == texts[1]) << "1 vs 2 threads differ at " << first_difference(texts[0], texts[1]);
  EXPECT_TRUE(texts[1] == texts[2]) << "two runs differ at " << first_difference(texts[1], texts[2]);
  remove_unless_failed(dir);
}

// Every scenario of scenarios/ that runs on its own (the MRCLAM ones replay data, below).
INSTANTIATE_TEST_SUITE_P(ShippedScenarios, Determinism,
                         ::testing::Values(Case{"board-demo", 5.0}, Case{"mars-traverse", 12.0}, Case{"forest", 8.0},
                                           Case{"mars-camera", 2.0}, Case{"forest-stereo", 2.0},
                                           Case{"mars-stereo", 2.0}),
                         [](const auto& param_info) {
                           std::string name = param_info.param.scenario;
                           for (char& ch : name)
                             if (ch == '-') ch = '_';
                           return name;
                         });

TEST(Determinism, EveryShippedScenarioIsCovered) {
  std::vector<std::string> covered{"board-demo", "mars-traverse", "forest", "mars-camera", "forest-stereo",
                                   "mars-stereo", "mrclam", "mrclam-anonymous"};
  for (const auto& entry : fs::directory_iterator(fs::path(VTB_SOURCE_DIR) / "scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string stem = entry.path().stem().string();
    EXPECT_NE(std::find(covered.begin(), covered.end(), stem), covered.end())
        << "scenarios/" << stem << ".yaml has no determinism case";
  }
}

// The MRCLAM scenarios on robot 1's first 120 s, replayed twice and with 1 and 2 threads.
TEST(Determinism, MrclamReplaysWithOneAndTwoThreads) {
  const char* env = std::getenv("VTB_DATA_DIR");
  const fs::path data = (env != nullptr && *env != '\0' ? fs::path(env) : fs::path(VTB_SOURCE_DIR).parent_path() /
                                                                             "shared" / "data") /
                        "mrclam" / "MRCLAM_Dataset6";
  if (!fs::exists(data / "Robot1_Odometry.dat")) GTEST_SKIP() << "MRCLAM Dataset 6 not in " << data;
  const fs::path dir = scratch("determinism-mrclam", true);
  const fs::path imported = dir / "robot1.mcap";
  const Result imp = vtb::test::vtb("import mrclam " + data.string() + " --robot 1 -q -o " + imported.string());
  ASSERT_EQ(imp.status, 0) << imp.output;
  for (const char* scenario : {"mrclam", "mrclam-anonymous"}) {
    std::vector<std::string> texts;
    for (const char* run : {"t1", "t2", "t2-again"}) {
      const std::string threads = std::string(run).substr(1, 1);
      const fs::path rec = dir / (std::string(scenario) + "-" + run + ".mcap");
      const Result r = vtb::test::vtb("replay " + imported.string() + " --scenario " + std::string(VTB_SOURCE_DIR) +
                                      "/scenarios/" + scenario + ".yaml -q --duration 120 --threads " + threads +
                                      " --out " + (dir / (std::string(scenario) + "-" + run)).string() +
                                      " --record " + rec.string());
      ASSERT_EQ(r.status, 0) << r.output;
      texts.push_back(log_cat(rec));
    }
    EXPECT_TRUE(texts[0] == texts[1]) << scenario << ": 1 vs 2 threads differ at " << first_difference(texts[0], texts[1]);
    EXPECT_TRUE(texts[1] == texts[2]) << scenario << ": two runs differ at " << first_difference(texts[1], texts[2]);
  }
  remove_unless_failed(dir);
}

}  // namespace
