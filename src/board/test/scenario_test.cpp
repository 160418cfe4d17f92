// One test per class of scenario error: each names the line (and column) and says what to do.

#include <gtest/gtest.h>

#include "test_components.hpp"

namespace vtb {
namespace {

/// Building `yaml` must fail with an InputError at `line` whose text contains `needle`.
void expect_error(const std::string& yaml, int line, const std::string& needle, std::vector<std::string> sets = {}) {
  try {
    auto board = test::board_from(yaml, std::move(sets));
    ADD_FAILURE() << "no error; expected one at line " << line << " containing '" << needle << "'";
  } catch (const InputError& e) {
    ASSERT_TRUE(e.where().has_value()) << e.what();
    EXPECT_EQ(e.where()->line, line) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    if (line > 0) {
      EXPECT_NE(std::string(e.what()).find("test.yaml:" + std::to_string(line)), std::string::npos) << e.what();
    }
  }
}

const std::string kHeader = "seed: 1\nduration: 10\n";  // lines 1-2

TEST(ScenarioErrors, YamlSyntaxError) {
  expect_error(kHeader + "components:\n  - name: a\n    type: [util.constant\n", 5, "YAML syntax error");
}

TEST(ScenarioErrors, EmptyFile) { expect_error("", 1, "empty"); }

TEST(ScenarioErrors, UnknownTopLevelKeyWithSuggestion) {
  expect_error(kHeader + "componets:\n  - name: a\n", 3, "did you mean 'components'?");
}

TEST(ScenarioErrors, UnknownComponentKey) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    parms: {}\n", 6,
               "did you mean 'params'?");
}

TEST(ScenarioErrors, UnknownComponentTypeWithSuggestion) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constnat\n", 5, "did you mean 'util.constant'?");
}

TEST(ScenarioErrors, UnknownParameterWithSuggestion) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params:\n      valeu: 3\n", 7,
               "did you mean 'value'?");
}

TEST(ScenarioErrors, WrongValueType) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params: {value: high}\n", 6,
               "expects a number");
}

TEST(ScenarioErrors, NegativeDuration) { expect_error("seed: 1\nduration: -5\ncomponents: []\n", 2, "positive"); }

TEST(ScenarioErrors, MissingDuration) { expect_error("seed: 1\ncomponents: []\n", 1, "duration"); }

TEST(ScenarioErrors, NegativeSeed) { expect_error("seed: -1\nduration: 1\ncomponents: []\n", 1, "non-negative"); }

TEST(ScenarioErrors, NegativeRate) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params:\n      rate_hz: -10\n", 7,
               "outside its valid range");
}

TEST(ScenarioErrors, ZeroRate) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n    params: {rate_hz: 0}\n", 6,
               "rate_hz");
}

TEST(ScenarioErrors, MissingRequiredParameter) {
  expect_error(kHeader + "components:\n  - name: a\n    type: test.needs_param\n", 4, "needs the parameter 'size_m'");
}

TEST(ScenarioErrors, ChoiceNotAllowed) {
  expect_error(kHeader + "components:\n  - name: a\n    type: test.needs_param\n    params: {size_m: 1, mode: fsat}\n",
               6, "did you mean 'fast'?");
}

TEST(ScenarioErrors, DuplicateComponentName) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\n  - name: a\n    type: util.constant\n", 6,
               "exists already");
}

TEST(ScenarioErrors, ReservedComponentName) {
  expect_error(kHeader + "components:\n  - name: board\n    type: util.constant\n", 4, "reserved");
}

TEST(ScenarioErrors, MalformedConnection) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\nconnections:\n  - a.out => b.in\n", 7,
               "producer.port -> consumer.port");
}

TEST(ScenarioErrors, UnknownComponentInConnection) {
  expect_error(kHeader +
                   "components:\n  - name: walk\n    type: util.random_walk\n  - name: g\n    type: util.gain\n"
                   "connections:\n  - wlak.out -> g.in\n",
               9, "did you mean 'walk'?");
}

TEST(ScenarioErrors, UnknownPortInConnection) {
  expect_error(kHeader +
                   "components:\n  - name: walk\n    type: util.random_walk\n  - name: g\n    type: util.gain\n"
                   "connections:\n  - walk.output -> g.in\n",
               9, "did you mean 'out'?");
}

TEST(ScenarioErrors, ConnectionTypeMismatch) {
  expect_error(kHeader +
                   "components:\n  - name: walk\n    type: util.random_walk\n  - name: n\n    type: test.needs_param\n"
                   "    params: {size_m: 1}\nconnections:\n  - walk.out -> n.vec\n",
               10, "type mismatch, walk.out publishes vtb.Scalar but n.vec takes vtb.Vector3");
}

TEST(ScenarioErrors, InputConnectedTwice) {
  expect_error(kHeader +
                   "components:\n  - name: a\n    type: util.constant\n  - name: b\n    type: util.constant\n"
                   "  - name: g\n    type: util.gain\nconnections:\n  - a.out -> g.in\n  - b.out -> g.in\n",
               12, "already connected");
}

TEST(ScenarioErrors, TriggerCycle) {
  expect_error(kHeader +
                   "components:\n  - name: g1\n    type: util.gain\n  - name: g2\n    type: util.gain\n"
                   "connections:\n  - g1.out -> g2.in\n  - g2.out -> g1.in\n",
               10, "trigger cycle: g1 -> g2 -> g1");
}

TEST(ScenarioErrors, SelfTriggerCycle) {
  expect_error(kHeader + "components:\n  - name: g\n    type: util.gain\nconnections:\n  - g.out -> g.in\n", 7,
               "trigger cycle: g -> g");
}

TEST(ScenarioErrors, PassiveFeedbackIsNoCycle) {
  // sum.b is passive: a feedback loop through it is allowed.
  auto board = test::board_from(kHeader +
                                "components:\n  - name: w\n    type: util.random_walk\n  - name: s\n    type: util.sum\n"
                                "connections:\n  - w.out -> s.a\n  - s.out -> s.b\n");
  EXPECT_EQ(board->order().size(), 3u);
}

TEST(ScenarioErrors, ScheduleNamesNonRuntimeParameter) {
  expect_error(kHeader +
                   "components:\n  - name: a\n    type: util.random_walk\nschedule:\n  - at: 1\n    set: {a.sigma: 2}\n",
               8, "cannot be changed while running");
}

TEST(ScenarioErrors, ScheduleValueInvalid) {
  expect_error(kHeader + "components:\n  - name: a\n    type: util.constant\nschedule:\n  - at: 1\n    set: {a.value: x}\n",
               8, "expects a number");
}

TEST(ScenarioErrors, OverrideUnknownComponentAndParameter) {
  const std::string yaml = kHeader + "components:\n  - name: walk\n    type: util.random_walk\n";
  try {
    test::board_from(yaml, {"wlk.sigma=2"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--set wlk.sigma=2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("did you mean 'walk'?"), std::string::npos) << e.what();
  }
  try {
    test::board_from(yaml, {"walk.sigam=2"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'sigma'?"), std::string::npos) << e.what();
  }
  try {
    test::board_from(yaml, {"walk.sigma=-1"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outside its valid range"), std::string::npos) << e.what();
  }
  Scenario s = parse_scenario(yaml, "test.yaml");
  EXPECT_THROW(add_override(s, "walk.sigma"), InputError);
  EXPECT_THROW(add_override(s, "sigma=2"), InputError);
}

TEST(Scenario, OverridesApplyAfterFileValues) {
  auto board = test::board_from(kHeader + "components:\n  - name: walk\n    type: util.random_walk\n"
                                          "    params: {sigma: 1.0}\n",
                                {"walk.sigma=0.25"});
  EXPECT_EQ(board->get("walk").find_param("sigma")->value_json(), 0.25);
}

TEST(Scenario, ParsesAllSections) {
  const Scenario s = parse_scenario(kHeader + "description: d\nrealtime_factor: 2\ncomponents:\n"
                                              "  - name: a\n    type: util.constant\n    params: {value: '3'}\n"
                                              "world: {generator: flat}\nrobot: {speed: 1}\n",
                                    "test.yaml");
  EXPECT_EQ(s.seed, 1u);
  EXPECT_EQ(s.duration_s, 10.0);
  EXPECT_EQ(s.realtime_factor, 2.0);
  EXPECT_EQ(s.description, "d");
  ASSERT_EQ(s.components.size(), 1u);
  EXPECT_EQ(s.components[0].where.line, 6);
  EXPECT_TRUE(s.world.node.IsMap());
  EXPECT_TRUE(s.robot.node.IsMap());
  EXPECT_EQ(yaml_to_json(s.components[0].params[0].value.node), "3") << "quoted scalars stay strings";
}

TEST(Scenario, YamlToJsonReadsNumbersAndBooleans) {
  EXPECT_EQ(yaml_to_json(YAML::Load("42")), 42);
  EXPECT_EQ(yaml_to_json(YAML::Load("4.5")), 4.5);
  EXPECT_EQ(yaml_to_json(YAML::Load("1e-3")), 1e-3);
  EXPECT_EQ(yaml_to_json(YAML::Load("true")), true);
  EXPECT_EQ(yaml_to_json(YAML::Load("abc")), "abc");
  EXPECT_EQ(yaml_to_json(YAML::Load("[1, 2]")), nlohmann::json::array({1, 2}));
}

}  // namespace
}  // namespace vtb
