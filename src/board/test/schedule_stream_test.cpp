// Issue #20: a scenario's schedule is read from yaml-cpp's event stream, one entry at a time,
// instead of as a node tree (which cost ~110 bytes per byte of YAML: a 48.7 MB schedule needed
// 5.13 GiB). Where the stream cannot be used (a flow-style file, anchors in the list, a byte-order
// mark) the list is read from the tree into the same entries: one reading, two sources.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include "test_components.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/board/yaml_input.hpp"

namespace vtb {
namespace {

const std::string kBlock =
    "seed: 1\n"                                         // 1
    "duration: 10\n"                                    // 2
    "components:\n"                                     // 3
    "  - {name: src, type: util.constant}\n"            // 4
    "  - {name: g, type: util.gain}\n"                  // 5
    "connections:\n"                                    // 6
    "  - src.out -> g.in\n"                             // 7
    "schedule:   # changes\n"                           // 8
    "  - at: 2.5\n"                                     // 9
    "    set: {g.gain: 3}\n"                            // 10
    "  - {at: 1, set: {g.gain: -0.5, src.value: 7}}\n"  // 11
    "# after the schedule\n"                            // 12
    "description: last key\n";                          // 13

/// The fields of every change, positions included.
std::vector<std::string> changes_of(const Scenario& s, bool with_positions = true) {
  std::vector<std::string> out;
  for (const auto& c : s.schedule) {
    out.push_back(fmt::format("{} {}.{} = {} ({}{})", c.at, c.component, c.param, c.value.json.dump(), c.value.text,
                              with_positions ? fmt::format(" at {}:{}", c.line, c.column) : std::string()));
  }
  return out;
}

TEST(ScheduleStream, BlockFileHandsEntriesOverAndLeavesTheRestOfTheTreeInPlace) {
  std::vector<YamlLite> entries;
  const StreamedYaml y = load_yaml_streaming(kBlock, "s.yaml", "schedule", [&](const YamlLite& e) { entries.push_back(e); });
  ASSERT_TRUE(y.streamed);
  ASSERT_EQ(entries.size(), 2u);
  EXPECT_EQ(entries[0].line, 9);
  EXPECT_EQ(entries[1].line, 11);
  ASSERT_NE(entries[1].find("set"), nullptr);
  EXPECT_EQ(entries[1].find("set")->items.size(), 4u);
  EXPECT_TRUE(y.root["schedule"].IsNull()) << "the tree holds no schedule";
  EXPECT_EQ(y.root["description"].as<std::string>(), "last key");
  EXPECT_EQ(y.root["description"].Mark().line + 1, 13) << "the rest keeps its lines";
  EXPECT_EQ(y.root["connections"][0].Mark().line + 1, 7);
}

TEST(ScheduleStream, StreamedAndTreeReadingsGiveTheSameChanges) {
  const Scenario streamed = parse_scenario(kBlock, "s.yaml");
  EXPECT_EQ(changes_of(streamed), (std::vector<std::string>{"2500000000 g.gain = 3 (3 at 10:11)",
                                                            "1000000000 g.gain = -0.5 (-0.5 at 11:19)",
                                                            "1000000000 src.value = 7 (7 at 11:33)"}));
  EXPECT_EQ(streamed.text, kBlock) << "the scenario's text (recorded) is the file as written";
  EXPECT_EQ(streamed.description, "last key");

  // An anchor in the list, a flow-style file and a byte-order mark keep the list in the tree.
  std::string anchored = kBlock;
  anchored.replace(anchored.find("{g.gain: 3}"), 11, "{g.gain: &three 3}");
  const Scenario from_tree = parse_scenario(anchored, "s.yaml");
  EXPECT_EQ(changes_of(from_tree), changes_of(streamed));

  const Scenario bom = parse_scenario("\xEF\xBB\xBF" + kBlock, "s.yaml");
  EXPECT_EQ(changes_of(bom, false), changes_of(streamed, false));

  const Scenario flow = parse_scenario(
      "{seed: 1, duration: 10, components: [{name: src, type: util.constant}, {name: g, type: util.gain}],"
      " schedule: [{at: 2.5, set: {g.gain: 3}}, {at: 1, set: {g.gain: -0.5, src.value: 7}}], description: last key}",
      "s.yaml");
  EXPECT_EQ(changes_of(flow, false), changes_of(streamed, false));

  // The schedule as the last key, without a line break at the end; as an indentless list.
  const Scenario last = parse_scenario("seed: 1\nduration: 1\ncomponents: []\nschedule:\n- {at: 1, set: {g.gain: 2}}", "s.yaml");
  EXPECT_EQ(changes_of(last), (std::vector<std::string>{"1000000000 g.gain = 2 (2 at 5:17)"}));
}

TEST(ScheduleStream, ErrorsInEntriesKeepTheirPlaceAndTheirOrder) {
  const auto error_of = [](const std::string& yaml) {
    try {
      (void)parse_scenario(yaml, "s.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string bad = kBlock;
  bad.replace(bad.find("set: {g.gain: 3}"), 3, "sett");
  EXPECT_NE(error_of(bad).find("s.yaml:10:5: error: unknown key 'sett' in a schedule entry"), std::string::npos) << error_of(bad);
  bad = kBlock;
  bad.replace(bad.find("at: 2.5"), 7, "at: soon");
  EXPECT_NE(error_of(bad).find("s.yaml:9:9: error: 'at' must be a number, got 'soon'"), std::string::npos) << error_of(bad);
  bad = kBlock;
  bad.replace(bad.find("g.gain: -0.5"), 6, "gain");
  EXPECT_NE(error_of(bad).find("s.yaml:11:19: error: 'gain' must name a parameter as component.parameter"), std::string::npos)
      << error_of(bad);
  // An error before the schedule in the file's reading order is the one reported (as when the
  // schedule was read from the tree): here the components list is not a list.
  bad.replace(bad.find("components:\n"), 12, "components: 3\nrest:\n");
  EXPECT_NE(error_of(bad).find("unknown key 'rest' in the scenario"), std::string::npos) << error_of(bad);
}

// A string parameter takes a scheduled scalar's text as written, when the schedule is checked and
// when the change is made (the run read `007` as the number 7, which the check had accepted as
// the text "007", and failed mid-run).
TEST(ScheduleStream, AStringParameterTakesTheTextAsWrittenAtTheCheckAndAtTheChange) {
  class Labelled final : public Component {
   public:
    explicit Labelled(const ComponentContext& ctx) : Component(ctx) { periodic(1.0); }
    void tick(TimeNs) override { seen.push_back(label_.value()); }
    Param<std::string>& label_ = param<std::string>("label", "none").doc("a label").runtime();
    std::vector<std::string> seen;
  };
  Registry registry = test::test_registry();
  registry.add_component<Labelled>("test.labelled", ComponentKind::kUtility, "has a label");
  Board board(parse_scenario("seed: 1\nduration: 3\ncomponents:\n  - {name: l, type: test.labelled}\n"
                             "schedule:\n  - {at: 1, set: {l.label: 007}}\n  - {at: 2, set: {l.label: 'x y'}}\n",
                             "t.yaml"),
              registry);
  SchedulerOptions options;
  options.duration = seconds_to_ns(3.0);
  (void)Scheduler(board, options).run();
  EXPECT_EQ(static_cast<Labelled&>(board.get("l")).seen, (std::vector<std::string>{"none", "007", "x y", "x y"}));
}

}  // namespace
}  // namespace vtb
