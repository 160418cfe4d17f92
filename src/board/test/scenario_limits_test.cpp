// Issue #20: bounded resources and clear errors on hostile scenario input (aliases, duplicate keys,
// devices, absurd times, `--set board.x`), and the indexed board construction that keeps
// validation linear in the number of components, connections and scheduled changes.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include "test_components.hpp"

namespace vtb {
namespace {

/// Building `yaml` (with `sets`) must fail with an InputError at `line` whose text contains `needle`.
std::string expect_error(const std::string& yaml, int line, const std::string& needle, std::vector<std::string> sets = {}) {
  try {
    auto board = test::board_from(yaml, std::move(sets));
    ADD_FAILURE() << "no error; expected one at line " << line << " containing '" << needle << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(e.where().has_value()) << what;
    if (e.where()) {
      EXPECT_EQ(e.where()->line, line) << what;
    }
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    return what;
  }
  return {};
}

const std::string kHeader = "seed: 1\nduration: 10\n";  // lines 1-2

/// Ten levels of ten aliases (the "billion laughs" shape, 10^10 nodes when expanded) as one flow
/// sequence: [&l0 [x, ...], &l1 [*l0, ...], ..., &l9 [*l8, ...]].
std::string alias_bomb() {
  std::string yaml = "[&l0 [x, x, x, x, x, x, x, x, x, x]";
  for (int i = 1; i < 10; ++i) {
    yaml += fmt::format(", &l{} [", i);
    for (int k = 0; k < 10; ++k) yaml += fmt::format("{}*l{}", k ? ", " : "", i - 1);
    yaml += "]";
  }
  return yaml + "]";
}

TEST(ScenarioLimits, NestedAliasesInAParameterAreBounded) {
  const std::string yaml = kHeader + "components:\n  - name: a\n    type: util.constant\n    params:\n      value: " +
                           alias_bomb() + "\n";
  const std::string what = expect_error(yaml, 7, "alias");
  EXPECT_NE(what.find("100000"), std::string::npos) << "the message states the limit: " << what;
  EXPECT_LT(what.size(), 600u) << "the message quotes no expanded value";
}

TEST(ScenarioLimits, NestedAliasesInAScheduleValueAreBounded) {
  const std::string yaml = kHeader + "components:\n  - name: g\n    type: util.gain\nschedule:\n  - at: 1\n    set:\n"
                           "      g.gain: " + alias_bomb() + "\n";
  const std::string what = expect_error(yaml, 9, "alias");
  EXPECT_LT(what.size(), 600u) << what;
}

TEST(ScenarioLimits, ModestAliasesStillWork) {
  auto board = test::board_from(kHeader + "components:\n  - name: a\n    type: util.constant\n"
                                          "    params: &p {value: 3}\n  - name: b\n    type: util.constant\n"
                                          "    params: *p\n");
  EXPECT_EQ(board->get("b").find_param("value")->value_json(), 3.0);
}

TEST(ScenarioLimits, RecursiveAliasIsAnError) {
  // yaml-cpp resolves an alias inside its own anchor to a cyclic node: converting it would recurse forever.
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params: {value: &r [1, *r]}\n", 6,
               "recursive");
}

TEST(ScenarioLimits, NonScalarKeysAreErrors) {
  // Found by scenario_fuzz: a complex key (`? - at: 2.5`) escaped as YAML::TypedBadConversion.
  expect_error(kHeader + "components: []\n? - at: 2.5\n  : x\n", 4, "mapping key");
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params: {[value]: 1}\n", 6, "mapping key");
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params: {: 1}\n", 6, "mapping key");
}

TEST(ScenarioLimits, DeepNestingIsAnError) {
  std::string deep(200, '[');
  deep += std::string(200, ']');
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params: {value: " + deep + "}\n", 6,
               "nested");
}

TEST(ScenarioErrors, DuplicateTopLevelKey) {
  const std::string what = expect_error("seed: 7\nduration: 10\nseed: 8\ncomponents: []\n", 3, "duplicate key 'seed'");
  EXPECT_NE(what.find("line 1"), std::string::npos) << "names the first one: " << what;
}

TEST(ScenarioErrors, DuplicateKeyInParams) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params:\n      value: 1\n      value: 2\n",
               8, "duplicate key 'value'");
}

TEST(ScenarioErrors, DuplicateKeyInFlowMapAndSchedule) {
  expect_error(kHeader + "components:\n  - name: g\n    type: util.gain\nschedule:\n  - {at: 1, at: 2, set: {g.gain: 2}}\n",
               7, "duplicate key 'at'");
}

TEST(ScenarioErrors, DuplicateKeyInAModuleSection) {
  // world/robot sections are parsed by other modules from the same document: checked here, once.
  expect_error(kHeader + "components: []\nworld:\n  generator: flat\n  generator: mars\n", 6, "duplicate key 'generator'");
}

TEST(ScenarioErrors, OverrideOfTheBoardIsAnError) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n", 0, "board", {"board.anything=1"});
}

TEST(ScenarioErrors, DurationBeyondTheClock) {
  expect_error("seed: 1\nduration: 1e10\ncomponents: []\n", 2, "at most");
  expect_error("seed: 1\nduration: 1e300\ncomponents: []\n", 2, "at most");
}

TEST(ScenarioErrors, ScheduleTimeBeyondTheClock) {
  expect_error(kHeader + "components:\n  - name: g\n    type: util.gain\nschedule:\n  - at: 1e10\n    set: {g.gain: 2}\n",
               7, "at most");
}

TEST(ScenarioErrors, LongValueIsQuotedAsAnExcerpt) {
  const std::string big(5'000'000, '7');
  const std::string what =
      expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params: {value: [" + big + "]}\n", 6,
                   "expects a number");
  EXPECT_LT(what.size(), 600u);
  const std::string what2 = expect_error("seed: " + big + "x\nduration: 1\ncomponents: []\n", 1, "seed");
  EXPECT_LT(what2.size(), 600u);
}

TEST(ScenarioErrors, ControlBytesAreEscapedInMessages) {
  const std::string what = expect_error("seed: \"a\\x01b\"\nduration: 1\ncomponents: []\n", 1, "seed");
  EXPECT_EQ(what.find('\x01'), std::string::npos) << what;
}

TEST(ScenarioFiles, DevicesAreRefused) {
  EXPECT_THROW((void)load_scenario("/dev/zero"), InputError);
  EXPECT_THROW((void)load_scenario("/dev/null"), InputError);
}

/// A chain of `n` gains fed by one constant, with a scheduled change per gain and the last gain
/// listed first (so the order is not the file order).
std::string big_scenario(int n) {
  std::string yaml = kHeader + "components:\n";
  for (int i = n - 1; i >= 0; --i) yaml += fmt::format("  - {{name: g{}, type: util.gain}}\n", i);
  yaml += "  - {name: src, type: util.constant}\nconnections:\n  - src.out -> g0.in\n";
  for (int i = 1; i < n; ++i) yaml += fmt::format("  - g{}.out -> g{}.in\n", i - 1, i);
  yaml += "schedule:\n";
  for (int i = 0; i < n; ++i) yaml += fmt::format("  - {{at: {}, set: {{g{}.gain: 2}}}}\n", i % 10, i);
  return yaml;
}

TEST(ScenarioScaling, LargeBoardIsBuiltAndOrderedByIndex) {
  const int n = 5000;
  auto board = test::board_from(big_scenario(n));
  const auto& order = board->order();
  ASSERT_EQ(order.size(), static_cast<std::size_t>(n + 2));  // with the board's own component
  std::vector<std::size_t> position(n, 0);
  std::size_t src = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::string& name = order[k]->name();
    if (name == "src") src = k;
    if (name[0] == 'g') position[std::stoul(name.substr(1))] = k;
  }
  EXPECT_LT(src, position[0]);
  for (int i = 1; i < n; ++i) ASSERT_LT(position[i - 1], position[i]) << i;
  EXPECT_EQ(&board->get("g4321"), board->find("g4321"));
  EXPECT_EQ(board->find("g5000"), nullptr);
}

TEST(ScenarioScaling, ErrorsInALargeBoardNameTheRightLine) {
  const int n = 3000;
  // A duplicate name at the end, an unknown component in the last connection, a bad schedule entry.
  std::string dup = big_scenario(n);
  dup.insert(dup.find("connections:"), "  - {name: g7, type: util.gain}\n");
  expect_error(dup, 3 + n + 1 + 1, "exists already");
  std::string bad = big_scenario(n);
  bad.insert(bad.find("schedule:"), "  - g1.out -> nowhere.in\n");
  expect_error(bad, 6 + 2 * n, "no component named 'nowhere'");
  std::string sched = big_scenario(n) + "  - {at: 1, set: {g2999.gian: 2}}\n";
  expect_error(sched, 7 + 3 * n, "no parameter 'gian'");
}

}  // namespace
}  // namespace vtb
