#include <gtest/gtest.h>

#include "test_components.hpp"
#include "vtb/board/scheduler.hpp"

namespace vtb {
namespace {

RunSummary run(Board& board, double seconds) {
  SchedulerOptions options;
  options.duration = seconds_to_ns(seconds);
  return Scheduler(board, options).run();
}

const std::string kChain =
    "seed: 3\nduration: 1\ncomponents:\n"
    "  - name: walk\n    type: util.random_walk\n    params: {rate_hz: 100}\n"
    "  - name: pass\n    type: util.pass\n"
    "  - name: gain\n    type: util.gain\n    params: {gain: 3}\n"
    "  - name: sink\n    type: test.sink\n"
    "connections:\n  - walk.out -> pass.in\n  - pass.out -> gain.in\n  - gain.out -> sink.in\n";

TEST(Board, OrderPutsTriggerProducersFirst) {
  // Declared consumer-first: the order must still run producers before consumers.
  auto board = test::board_from(
      "seed: 1\nduration: 1\ncomponents:\n  - name: sink\n    type: test.sink\n  - name: gain\n    type: util.gain\n"
      "  - name: walk\n    type: util.random_walk\nconnections:\n  - gain.out -> sink.in\n  - walk.out -> gain.in\n");
  std::vector<std::string> names;
  for (const auto* c : board->order()) names.push_back(c->name());
  EXPECT_EQ(names, (std::vector<std::string>{"board", "walk", "gain", "sink"}));
}

TEST(Board, DisabledComponentPublishesNothing) {
  auto board = test::board_from(kChain, {"walk.enabled=false"});
  run(*board, 1.0);
  EXPECT_EQ(board->get("walk").outputs()[0]->published(), 0u);
  EXPECT_TRUE(static_cast<test::Sink&>(board->get("sink")).samples.empty());
  EXPECT_EQ(board->get("walk").stats().ticks, 0u);
}

TEST(Board, DisabledFilterPassesDataThroughBitIdentically) {
  // gain disabled: util.gain has no bypass, so nothing reaches the sink;
  // pass disabled: util.pass declares a bypass, so the very same payloads arrive.
  auto reference = test::board_from(kChain, {"gain.gain=1"});
  run(*reference, 1.0);
  auto bypassed = test::board_from(kChain, {"gain.gain=1", "pass.enabled=false"});
  run(*bypassed, 1.0);
  const auto& a = static_cast<test::Sink&>(reference->get("sink")).samples;
  const auto& b = static_cast<test::Sink&>(bypassed->get("sink")).samples;
  ASSERT_EQ(a.size(), 101u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].stamp, b[i].stamp);
    EXPECT_EQ(std::memcmp(&a[i]->value, &b[i]->value, sizeof(double)), 0);
  }
  EXPECT_EQ(bypassed->get("pass").stats().reactions, 0u) << "a disabled component's react() must not run";

  auto blocked = test::board_from(kChain, {"gain.enabled=false"});
  run(*blocked, 1.0);
  EXPECT_TRUE(static_cast<test::Sink&>(blocked->get("sink")).samples.empty());
}

TEST(Board, RuntimeParameterChangeIsAnEvent) {
  auto board = test::board_from(kChain + "schedule:\n  - at: 0.5\n    set: {gain.gain: 0.0}\n");
  auto& events = board->events().events;
  auto& sink_component = static_cast<test::Sink&>(board->get("sink"));
  run(*board, 1.0);
  ASSERT_EQ(events.published(), 1u);
  const auto event = events.latest();
  EXPECT_EQ(event->stamp, seconds_to_ns(0.5));
  EXPECT_EQ(event->value().kind, "param_change");
  EXPECT_EQ(event->value().data["component"], "gain");
  EXPECT_EQ(event->value().data["old"], 3.0);
  EXPECT_EQ(event->value().data["new"], 0.0);
  // From 0.5 s on the gain is 0: the samples stamped >= 0.5 s are all zero, the earlier ones not.
  int nonzero_after = 0;
  int nonzero_before = 0;
  for (const auto& s : sink_component.samples) {
    if (s.stamp >= seconds_to_ns(0.5)) nonzero_after += s->value != 0.0 ? 1 : 0;
    else nonzero_before += s->value != 0.0 ? 1 : 0;
  }
  EXPECT_EQ(nonzero_after, 0);
  EXPECT_GT(nonzero_before, 40);
}

TEST(Board, SetParamRejectsNonRuntimeParameters) {
  auto board = test::board_from(kChain);
  EXPECT_THROW(board->set_param("walk", "sigma", 2.0, 0), InputError);
  EXPECT_THROW(board->set_param("gain", "nope", 2.0, 0), InputError);
  EXPECT_THROW(board->set_param("gain", "gain", "x", 0), InputError);
  board->set_param("gain", "gain", 5.0, 0);
  EXPECT_EQ(board->get("gain").find_param("gain")->value_json(), 5.0);
}

TEST(Board, EachComponentHasItsOwnStream) {
  auto board = test::board_from(
      "seed: 9\nduration: 1\ncomponents:\n  - name: a\n    type: util.random_walk\n  - name: b\n"
      "    type: util.random_walk\n");
  EXPECT_NE(board->get("a").stream_seed(), board->get("b").stream_seed());
  EXPECT_EQ(board->get("a").stream_seed(), derive_seed(9, "a"));
}

}  // namespace
}  // namespace vtb
