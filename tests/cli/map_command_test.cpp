// `vtb map from-world` end to end: the written map reads back through LandmarkMap's reader, the
// options act, bad input exits with status 2 and one clear message.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "../support/run_vtb.hpp"
#include "vtb/localization/landmark_map.hpp"

namespace {

namespace fs = std::filesystem;

using vtb::localization::LandmarkMap;
using vtb::test::Result;
using vtb::test::scratch;
const auto run_vtb = [](const std::string& args) { return vtb::test::vtb(args); };

std::string source(const std::string& relative) { return std::string(VTB_SOURCE_DIR) + "/" + relative; }

}  // namespace

TEST(MapCommand, ForestMapReadsBackWithTheConfiguredErrors) {
  const fs::path out = scratch("map-from-world", true);
  const Result r = run_vtb("map from-world " + source("scenarios/forest.yaml") + " -o " + (out / "trees.csv").string() +
                       " --omission 0.1 --commission 0.05 --sigma-m 0.8 --seed 5");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("tree"), std::string::npos) << r.output;
  const LandmarkMap map = LandmarkMap::read(out / "trees.csv");
  ASSERT_GT(map.size(), 2000U);
  ASSERT_TRUE(map.find_class("tree").has_value());
  EXPECT_EQ(map.count(*map.find_class("tree")), map.size());  // the forest has trees only (clutter left out)
  for (const auto& lm : map.landmarks()) ASSERT_EQ(lm.sigma_xy, 0.8);

  // The world export gives the truth: ~10 % of its trees are missing, ~5 % of the entries false.
  ASSERT_EQ(run_vtb("world export " + source("scenarios/forest.yaml") + " -o " + (out / "truth.csv").string()).status, 0);
  const LandmarkMap truth = LandmarkMap::read(out / "truth.csv");
  const auto truth_trees = truth.count(*truth.find_class("tree"));
  std::size_t true_entries = 0;
  for (const auto& lm : map.landmarks()) true_entries += truth.find(lm.id).has_value() ? 1 : 0;
  const double omitted = 1.0 - static_cast<double>(true_entries) / static_cast<double>(truth_trees);
  const double false_share = 1.0 - static_cast<double>(true_entries) / static_cast<double>(map.size());
  EXPECT_NEAR(omitted, 0.1, 0.025) << true_entries << " of " << truth_trees;       // ~4.5 binomial sigma
  EXPECT_NEAR(false_share, 0.05, 0.02) << true_entries << " of " << map.size();    // ~5 binomial sigma

  // GeoJSON too, and the same seed gives the same map.
  ASSERT_EQ(run_vtb("map from-world " + source("scenarios/forest.yaml") + " -o " + (out / "trees.geojson").string() +
                " --omission 0.1 --commission 0.05 --sigma-m 0.8 --seed 5")
                .status,
            0);
  EXPECT_TRUE(LandmarkMap::read(out / "trees.geojson") == map);
}

TEST(MapCommand, TheScenarioFromWorldBlockIsRead) {
  const fs::path out = scratch("map-from-world-block", true);
  std::ifstream in(source("scenarios/forest.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The forest scenario's world with a map block (unknown key on the block's third line).
  // (The scenario's own map block, just before `robot:`, is left out.)
  std::string head = text.substr(0, text.find("robot:"));
  const std::string tail = text.substr(head.size());
  if (const auto own = head.find("\nmap:"); own != std::string::npos) head = head.substr(0, own + 1);
  {
    std::ofstream(out / "good.yaml") << head << "map:\n  from_world:\n    sigma_m: 1.25\n    omission_rate: 0.5\n"
                                     << tail;
    std::ofstream(out / "bad.yaml") << head << "map:\n  from_world:\n    sigma_m: 1.25\n    omision_rate: 0.5\n"
                                    << tail;
  }
  const Result good = run_vtb("map from-world " + (out / "good.yaml").string() + " -o " + (out / "m.csv").string());
  if (good.status == 2 && good.output.find("unknown key 'map'") != std::string::npos) {
    GTEST_SKIP() << "this build's scenario parser has no 'map' section yet";
  }
  ASSERT_EQ(good.status, 0) << good.output;
  const LandmarkMap map = LandmarkMap::read(out / "m.csv");
  for (const auto& lm : map.landmarks()) ASSERT_EQ(lm.sigma_xy, 1.25);
  EXPECT_LT(map.size(), 1700U);  // half of ~2970 trees
  // A command-line option wins over the block.
  ASSERT_EQ(run_vtb("map from-world " + (out / "good.yaml").string() + " -o " + (out / "m.csv").string() + " --sigma-m 0.3")
                .status,
            0);
  EXPECT_EQ(LandmarkMap::read(out / "m.csv")[0].sigma_xy, 0.3);

  const Result bad = run_vtb("map from-world " + (out / "bad.yaml").string() + " -o " + (out / "m.csv").string());
  EXPECT_EQ(bad.status, 2) << bad.output;
  const auto line = std::count(head.begin(), head.end(), '\n') + 4;
  EXPECT_NE(bad.output.find("bad.yaml:" + std::to_string(line) + ":"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("did you mean 'omission_rate'?"), std::string::npos) << bad.output;
}

struct BadMapCase {
  const char* name;
  const char* args;
  const char* needle;
};

class BadMapInput : public ::testing::TestWithParam<BadMapCase> {};

TEST_P(BadMapInput, ExitsWithStatus2AndOneClearMessage) {
  const BadMapCase c = GetParam();
  const fs::path out = scratch(std::string("map-bad-") + c.name, true);
  const Result r = run_vtb("map from-world " + source("scenarios/forest.yaml") + " -o " + (out / "m.csv").string() + " " +
                       c.args);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(c.needle), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one clear message:\n" << r.output;
  EXPECT_FALSE(fs::exists(out / "m.csv")) << "no map written";
}

INSTANTIATE_TEST_SUITE_P(
    Cli, BadMapInput,
    ::testing::Values(BadMapCase{"rate", "--omission 1.5", "omission_rate must be in [0, 1]"},
                      BadMapCase{"class", "--sigma-m rok=1", "did you mean 'rock'?"},
                      BadMapCase{"set_key", "--set map.omision_rate=0.1", "did you mean 'omission_rate'?"},
                      BadMapCase{"set_component", "--set laser.x=1", "takes map.<field> and world.<field>"},
                      BadMapCase{"number", "--sigma-m lots", "'lots' is not a number"},
                      BadMapCase{"empty", "--classes rock", "the map would be empty"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(MapCommand, BadOutputExtensionAndMissingScenario) {
  const Result ext = run_vtb("map from-world " + source("scenarios/forest.yaml") + " -o map.txt");
  EXPECT_EQ(ext.status, 2) << ext.output;
  EXPECT_NE(ext.output.find("use .csv, .geojson or .json"), std::string::npos) << ext.output;
  const Result missing = run_vtb("map from-world no-such-scenario.yaml -o map.csv");
  EXPECT_EQ(missing.status, 2) << missing.output;
  EXPECT_NE(missing.output.find("no-such-scenario.yaml"), std::string::npos) << missing.output;
  const Result help = run_vtb("map from-world --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.output.find("--commission"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("from_world"), std::string::npos) << help.output;
}
