// The recording's transform tree (docs/frames.md): for every shipped scenario (and an MRCLAM
// import replayed with scenarios/mrclam.yaml when the data is there), a short `vtb run --record
// all.mcap` (every output, with its Foxglove views) must give foxglove.FrameTransforms that form
// one tree, and every frame_id a view names must be connected to that tree's root. And a replay
// of a recording runs the detectors with the mounts the recording brought (vtb.frames).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "../support/run_vtb.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSource = VTB_SOURCE_DIR;

/// `vtb log cat` of a recording, one JSON object per message.
std::vector<json> cat(const fs::path& file, const std::string& topic = {}) {
  const auto r = vtb::test::vtb("log cat " + file.string() + (topic.empty() ? "" : " --topic " + topic));
  EXPECT_EQ(r.status, 0) << r.output;
  std::vector<json> messages;
  std::stringstream lines(r.output);
  for (std::string line; std::getline(lines, line);) messages.push_back(json::parse(line));
  return messages;
}

struct Tree {
  std::map<std::string, std::set<std::string>> parents;    // child -> every parent it was given
  std::map<std::string, std::set<std::string>> placed_by;  // child -> the topics giving its parent
  std::map<std::string, std::set<std::string>> frame_ids;  // frame_id -> view topics naming it
};

Tree tree_of(const std::vector<json>& messages) {
  Tree t;
  for (const auto& m : messages) {
    const std::string& topic = m["topic"].get_ref<const std::string&>();
    if (topic.find("/foxglove") == std::string::npos) continue;  // vtb channels: not views
    const json& body = m["message"];
    if (body.contains("transforms")) {
      for (const auto& tf : body["transforms"]) {
        t.parents[tf["child_frame_id"].get<std::string>()].insert(tf["parent_frame_id"].get<std::string>());
        t.placed_by[tf["child_frame_id"].get<std::string>()].insert(topic);
      }
    }
    if (body.contains("frame_id")) t.frame_ids[body["frame_id"].get<std::string>()].insert(topic);
    if (body.contains("entities")) {
      for (const auto& e : body["entities"]) t.frame_ids[e["frame_id"].get<std::string>()].insert(topic);
    }
  }
  return t;
}

/// Checks that the transforms form one tree and every view's frame_id hangs in it; returns the root.
std::string check_tree(const Tree& t, const std::string& what) {
  std::set<std::string> roots;
  for (const auto& [child, parents] : t.parents) {
    EXPECT_EQ(parents.size(), 1u) << what << ": frame '" << child << "' has " << parents.size() << " parents";
    for (const auto& p : parents) {
      if (t.parents.count(p) == 0) roots.insert(p);
    }
  }
  EXPECT_EQ(roots.size(), 1u) << what << ": the transforms form " << roots.size() << " trees";
  const std::string root = roots.empty() ? std::string() : *roots.begin();
  for (const auto& [frame, topics] : t.frame_ids) {
    std::string f = frame;
    std::set<std::string> seen;
    while (t.parents.count(f) != 0 && seen.insert(f).second) f = *t.parents.at(f).begin();
    EXPECT_EQ(f, root) << what << ": frame_id '" << frame << "' (of " << *topics.begin()
                       << ") is not connected to the root '" << root << "'";
  }
  return root;
}

std::string parent_of(const Tree& t, const std::string& child) {
  const auto it = t.parents.find(child);
  return it == t.parents.end() || it->second.empty() ? std::string() : *it->second.begin();
}

struct Case {
  std::string scenario;
  double duration_s;
  bool localization = false;  // has a Visual GPS with odometry
  std::string truth = "rover.truth";
};

class ShippedScenario : public ::testing::TestWithParam<Case> {};

TEST_P(ShippedScenario, EveryViewFrameIsInTheTransformTree) {
  const Case& c = GetParam();
  const fs::path dir = vtb::test::scratch("frame-tree-" + c.scenario, true);
  const auto r = vtb::test::vtb("run " + kSource + "/scenarios/" + c.scenario + ".yaml -q --duration " +
                                std::to_string(c.duration_s) + " --record " + (dir / "all.mcap").string() + " --out " +
                                dir.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const Tree t = tree_of(cat(dir / "all.mcap"));
  if (c.scenario == "board-demo") {
    EXPECT_TRUE(t.frame_ids.empty() && t.parents.empty()) << "the IO-board alone has no views and no frames";
    return;
  }
  EXPECT_FALSE(t.frame_ids.empty()) << "no view names a frame: the test would prove nothing";
  EXPECT_EQ(check_tree(t, c.scenario), "world");
  // REP 105: world = map in a simulation, map -> odom -> base_link, the truth beside them.
  EXPECT_EQ(parent_of(t, "map"), "world");
  EXPECT_EQ(parent_of(t, "odom"), "map");
  EXPECT_EQ(parent_of(t, "base_link"), "odom");
  EXPECT_EQ(parent_of(t, "base_link_truth"), "world");
  EXPECT_EQ(t.placed_by.at("base_link_truth"), std::set<std::string>{c.truth + "/foxglove/transforms"});
  if (c.localization) {
    // The Visual GPS's estimate places odom in the map, the odometry it uses base_link in odom
    // (and the ideal odometry places nothing).
    EXPECT_EQ(t.placed_by.at("odom"), std::set<std::string>{"visual_gps.map_odom/foxglove/transforms"});
    EXPECT_EQ(t.placed_by.at("base_link"), std::set<std::string>{"odometry_error.out/foxglove/transforms"});
  } else {
    // Nothing estimates map -> odom: the identity; base_link is then where the truth is.
    EXPECT_EQ(t.placed_by.at("odom"), std::set<std::string>{"frames/foxglove/transforms"});
    EXPECT_EQ(t.placed_by.at("base_link"), std::set<std::string>{c.truth + "/foxglove/transforms"});
  }
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ShippedScenario,
                         ::testing::Values(Case{"mars-traverse", 4.0, true}, Case{"forest", 3.0, true, "harvester.truth"},
                                           // The stereo pair sees fewer trees: the filter converges after ~25 s.
                                           Case{"forest-stereo", 30.0, true, "harvester.truth"},
                                           // The first map -> odom of the stereo rover comes with its first fix.
                                           Case{"mars-stereo", 40.0, true},
                                           Case{"mars-camera", 2.0}, Case{"board-demo", 2.0}),
                         [](const auto& test) {
                           std::string name = test.param.scenario;
                           for (char& ch : name) ch = ch == '-' ? '_' : ch;
                           return name;
                         });

TEST(FrameTree, EveryShippedScenarioIsCovered) {
  std::set<std::string> covered{"mars-traverse", "forest", "forest-stereo", "mars-stereo", "mars-camera", "board-demo",
                                "mrclam", "mrclam-anonymous"};
  for (const auto& entry : fs::directory_iterator(kSource + "/scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_EQ(covered.count(entry.path().stem().string()), 1u) << entry.path() << " is not checked here";
  }
}

TEST(FrameTree, ARecordingOfSomeTopicsStillHasOneTree) {
  // mars-traverse's own recording (scans, truth, odometry; no Visual GPS topics): the estimate's
  // map -> odom is left out with the odometry it belongs to, so map -> odom is the identity and
  // base_link is where the truth is.
  const fs::path dir = vtb::test::scratch("frame-tree-own", true);
  const auto own = vtb::test::vtb("run " + kSource + "/scenarios/mars-traverse.yaml -q --duration 2 --out " + dir.string());
  ASSERT_EQ(own.status, 0) << own.output;
  const Tree t = tree_of(cat(dir / "recording.mcap"));
  EXPECT_EQ(check_tree(t, "mars-traverse's recording"), "world");
  EXPECT_EQ(t.placed_by.at("odom"), std::set<std::string>{"frames/foxglove/transforms"});
  EXPECT_EQ(t.placed_by.at("base_link"), std::set<std::string>{"rover.truth/foxglove/transforms"});
  EXPECT_EQ(t.frame_ids.count("laser_front"), 1u);
}

fs::path mrclam_dir() {
  const char* env = std::getenv("VTB_DATA_DIR");
  const fs::path root = env != nullptr && *env != '\0' ? fs::path(env) : fs::path(kSource).parent_path() / "shared" / "data";
  return root / "mrclam" / "MRCLAM_Dataset6";
}

TEST(FrameTree, MrclamReplayViewsAreInTheTransformTree) {
  if (!fs::exists(mrclam_dir() / "Robot1_Odometry.dat")) GTEST_SKIP() << "MRCLAM data not found at " << mrclam_dir();
  const fs::path dir = vtb::test::scratch("frame-tree-mrclam", true);
  const auto imp = vtb::test::vtb("import mrclam " + mrclam_dir().string() + " --robot 1 -q -o " + (dir / "r1.mcap").string());
  ASSERT_EQ(imp.status, 0) << imp.output;
  const auto rep = vtb::test::vtb("replay " + (dir / "r1.mcap").string() + " --scenario " + kSource +
                                  "/scenarios/mrclam.yaml -q --duration 30 --out " + (dir / "out").string() +
                                  " --record " + (dir / "all.mcap").string());
  ASSERT_EQ(rep.status, 0) << rep.output;
  const Tree t = tree_of(cat(dir / "all.mcap"));
  EXPECT_FALSE(t.frame_ids.empty());
  EXPECT_EQ(check_tree(t, "MRCLAM replay"), "map");  // a data set's reference frame is its map
  EXPECT_EQ(parent_of(t, "odom"), "map");
  EXPECT_EQ(parent_of(t, "base_link"), "odom");
  EXPECT_EQ(parent_of(t, "base_link_truth"), "map");
  EXPECT_EQ(t.frame_ids.count("base_link"), 1u) << "the sightings are in base_link";
  EXPECT_EQ(t.placed_by.at("odom"), std::set<std::string>{"vgps.map_odom/foxglove/transforms"});
  EXPECT_EQ(t.placed_by.at("base_link"), std::set<std::string>{"odometry.odom/foxglove/transforms"});
}

TEST(FrameTree, AReplayRunsTheDetectorsWithTheRecordedMounts) {
  // The forest's detectors have no mount parameters: in a replay, their lasers' mounts come from
  // the recording's vtb.frames. The detections must be those of the run, bit for bit.
  const fs::path dir = vtb::test::scratch("frame-tree-replay", true);
  const std::string off = " --set visual_gps.enabled=false";
  const auto run = vtb::test::vtb("run " + kSource + "/scenarios/forest.yaml -q --duration 2 --out " +
                                  (dir / "run").string() + " --record " + (dir / "run.mcap").string() + off);
  ASSERT_EQ(run.status, 0) << run.output;
  const auto rep = vtb::test::vtb("replay " + (dir / "run.mcap").string() + " --scenario " + kSource +
                                  "/scenarios/forest.yaml -q --out " + (dir / "replay").string() + " --record " +
                                  (dir / "replay.mcap").string() + off);
  ASSERT_EQ(rep.status, 0) << rep.output;
  for (const char* topic : {"trees_front.landmarks", "trees_rear.landmarks"}) {
    const auto a = cat(dir / "run.mcap", topic);
    const auto b = cat(dir / "replay.mcap", topic);
    ASSERT_EQ(a.size(), 21u) << topic;  // 10 Hz over [0, 2] s
    ASSERT_EQ(a.size(), b.size()) << topic;
    std::size_t detections = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i]["log_time_ns"], b[i]["log_time_ns"]) << topic << " #" << i;
      EXPECT_EQ(a[i]["message"], b[i]["message"]) << topic << " #" << i;
      detections += a[i]["message"]["data"]["landmarks"].size();
    }
    EXPECT_GT(detections, 20u) << topic << ": trees must be detected for the comparison to mean something";
    EXPECT_EQ(a[0]["message"]["frame"], "base_link");
  }
}

}  // namespace
