#include <gtest/gtest.h>

#include <chrono>

#include "test_components.hpp"
#include "vtb/board/scheduler.hpp"

namespace vtb {
namespace {

RunSummary run(Board& board, double seconds, double realtime = 0.0) {
  SchedulerOptions options;
  options.duration = seconds_to_ns(seconds);
  options.realtime_factor = realtime;
  return Scheduler(board, options).run();
}

std::vector<double> walk_values(std::uint64_t seed, const std::string& name = "walk") {
  auto board = test::board_from("seed: " + std::to_string(seed) +
                                "\nduration: 1\ncomponents:\n  - name: " + name +
                                "\n    type: util.random_walk\n    params: {rate_hz: 200}\n"
                                "  - name: sink\n    type: test.sink\nconnections:\n  - " +
                                name + ".out -> sink.in\n");
  run(*board, 2.0);
  std::vector<double> values;
  for (const auto& s : static_cast<test::Sink&>(board->get("sink")).samples) values.push_back(s->value);
  return values;
}

TEST(Scheduler, SameSeedSameStreamsBitIdentical) {
  const auto a = walk_values(42);
  const auto b = walk_values(42);
  ASSERT_EQ(a.size(), 401u);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

TEST(Scheduler, DifferentSeedOrNameDifferentStreams) {
  const auto a = walk_values(42);
  const auto b = walk_values(43);
  const auto c = walk_values(42, "other_walk");
  int same_ab = 0;
  int same_ac = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    same_ab += a[i] == b[i] ? 1 : 0;
    same_ac += a[i] == c[i] ? 1 : 0;
  }
  EXPECT_EQ(same_ab, 0);
  EXPECT_EQ(same_ac, 0);
}

TEST(Scheduler, PeriodicRatesAndPhases) {
  auto board = test::board_from(
      "seed: 1\nduration: 1\ncomponents:\n"
      "  - name: fast\n    type: util.constant\n    params: {rate_hz: 100}\n"
      "  - name: slow\n    type: util.constant\n    params: {rate_hz: 3, phase_s: 0.25}\n"
      "  - name: fs\n    type: test.sink\n  - name: ss\n    type: test.sink\n"
      "connections:\n  - fast.out -> fs.in\n  - slow.out -> ss.in\n");
  run(*board, 10.0);
  const auto& fast = static_cast<test::Sink&>(board->get("fs")).samples;
  const auto& slow = static_cast<test::Sink&>(board->get("ss")).samples;
  EXPECT_EQ(fast.size(), 1001u);  // t = 0, 0.01, ..., 10.0
  // slow: 0.25 + k/3 <= 10  =>  k = 0..29
  ASSERT_EQ(slow.size(), 30u);
  EXPECT_EQ(slow[0].stamp, seconds_to_ns(0.25));
  EXPECT_EQ(slow[3].stamp, seconds_to_ns(1.25));
  // Integer schedule: no drift after many periods.
  EXPECT_EQ(fast.back().stamp, seconds_to_ns(10.0));
}

TEST(Scheduler, TriggeredConsumersRunInTheSameInstantAfterTheirProducers) {
  auto board = test::board_from(
      "seed: 1\nduration: 1\ncomponents:\n  - name: sink\n    type: test.sink\n"
      "  - name: g2\n    type: util.gain\n  - name: g1\n    type: util.gain\n"
      "  - name: src\n    type: util.constant\n    params: {rate_hz: 10, value: 1}\n"
      "connections:\n  - src.out -> g1.in\n  - g1.out -> g2.in\n  - g2.out -> sink.in\n");
  run(*board, 1.0);
  const auto& sink = static_cast<test::Sink&>(board->get("sink"));
  ASSERT_EQ(sink.samples.size(), 11u);
  for (std::size_t i = 0; i < sink.samples.size(); ++i) {
    EXPECT_EQ(sink.reacted_at[i], sink.samples[i].stamp) << "the chain must complete within the instant";
  }
  EXPECT_EQ(board->get("g1").stats().reactions, 11u);
  EXPECT_EQ(board->get("sink").find_input("in")->dropped(), 0u);
}

TEST(Scheduler, PassiveInputsDoNotTriggerAndCountWhatTheyMiss) {
  auto board = test::board_from(
      "seed: 1\nduration: 1\ncomponents:\n  - name: src\n    type: util.random_walk\n    params: {rate_hz: 10}\n"
      "  - name: reader\n    type: test.slow_reader\nconnections:\n  - src.out -> reader.in\n");
  run(*board, 3.0);
  const auto& reader = board->get("reader");
  EXPECT_EQ(reader.stats().reactions, 0u);
  EXPECT_EQ(reader.stats().ticks, 4u);  // t = 0, 1, 2, 3
  // The ring holds 2: of 31 samples, 4 reads saw the latest, the rest that left the ring are drops.
  const auto* in = reader.find_input("in");
  EXPECT_EQ(in->received() + in->dropped(), 31u);
  EXPECT_GT(in->dropped(), 20u);
}

TEST(Scheduler, StopRequestEndsTheRunEarly) {
  auto board = test::board_from(
      "seed: 5\nduration: 100\ncomponents:\n  - name: walk\n    type: util.random_walk\n    params: {rate_hz: 100}\n"
      "  - name: stop\n    type: util.stop_when\n    params: {threshold: 2.0}\n"
      "connections:\n  - walk.out -> stop.in\n");
  const RunSummary summary = run(*board, 100.0);
  EXPECT_LT(summary.sim_time, seconds_to_ns(100.0));
  EXPECT_NE(summary.stopped_by.find("stop: value"), std::string::npos) << summary.stopped_by;
}

TEST(Scheduler, ComponentFailureIsARuntimeErrorNamingIt) {
  class Failing final : public Component {
   public:
    explicit Failing(const ComponentContext& ctx) : Component(ctx) { periodic(1.0); }
    void tick(TimeNs) override { throw std::runtime_error("sensor unplugged"); }
  };
  Registry registry = test::test_registry();
  registry.add_component<Failing>("test.failing", ComponentKind::kUtility, "fails");
  const Scenario s = parse_scenario("seed: 1\nduration: 1\ncomponents:\n  - name: bad\n    type: test.failing\n", "t.yaml");
  Board board(s, registry);
  try {
    run(board, 1.0);
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("component 'bad' (test.failing) failed"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sensor unplugged"), std::string::npos) << e.what();
  }
}

TEST(Scheduler, BadInputMetWhileRunningStaysAnInputError) {
  // A component that reads a damaged file while running (a playback reaching a corrupt chunk):
  // bad input, exit status 2 under the one rule, not a failure of the run.
  class Reading final : public Component {
   public:
    explicit Reading(const ComponentContext& ctx) : Component(ctx) { periodic(1.0); }
    void tick(TimeNs) override {
      throw InputError("corrupt MCAP data: Chunk: CRC mismatch (at byte offset 4096)", SourceLocation{"r.mcap", 0, 0},
                       "vtb log recover");
    }
  };
  Registry registry = test::test_registry();
  registry.add_component<Reading>("test.reading", ComponentKind::kUtility, "reads a damaged file");
  const Scenario s = parse_scenario("seed: 1\nduration: 1\ncomponents:\n  - name: rd\n    type: test.reading\n", "t.yaml");
  Board board(s, registry);
  try {
    run(board, 1.0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("component 'rd' (test.reading)"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("byte offset 4096"), std::string::npos) << e.what();
    ASSERT_TRUE(e.where().has_value());
    EXPECT_EQ(e.where()->file, "r.mcap");
    EXPECT_EQ(e.suggestion(), "vtb log recover");
  }
}

TEST(Scheduler, RealTimePacingWaitsForTheWallClock) {
  // 0.5 s of sim time at factor 5 must take at least 0.1 s of wall time (an upper bound would be
  // a timing assertion on a shared machine, so only the lower bound is checked).
  auto board = test::board_from(
      "seed: 1\nduration: 1\ncomponents:\n  - name: c\n    type: util.constant\n    params: {rate_hz: 20}\n");
  const auto t0 = std::chrono::steady_clock::now();
  run(*board, 0.5, 5.0);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(wall, 0.099);
}

}  // namespace
}  // namespace vtb

namespace vtb {
namespace {

// Publishes at irregular, self-chosen times through wakeups (as a playback source does).
class Irregular final : public Component {
 public:
  explicit Irregular(const ComponentContext& ctx) : Component(ctx) {}
  void start(TimeNs t0) override { request_wakeup(t0 + times_[0]); }
  void react(TimeNs now) override {
    out.publish(now, Scalar{static_cast<double>(next_)});
    if (++next_ < times_.size()) request_wakeup(times_[next_]);
  }
  Output<Scalar>& out = output<Scalar>("out", "irregular samples");

 private:
  std::vector<TimeNs> times_{0, 1'234, 999'999'999, 1'500'000'001};
  std::size_t next_ = 0;
};

TEST(Scheduler, WakeupsRunAComponentAtExactRequestedTimes) {
  Registry registry = test::test_registry();
  registry.add_component<Irregular>("test.irregular", ComponentKind::kUtility, "wakes itself");
  const Scenario s = parse_scenario(
      "seed: 1\nduration: 2\ncomponents:\n  - name: src\n    type: test.irregular\n  - name: sink\n    type: test.sink\n"
      "connections:\n  - src.out -> sink.in\n",
      "t.yaml");
  Board board(s, registry);
  SchedulerOptions options;
  options.duration = seconds_to_ns(2.0);
  const RunSummary summary = Scheduler(board, options).run();
  const auto& sink = static_cast<test::Sink&>(board.get("sink"));
  ASSERT_EQ(sink.samples.size(), 4u);
  EXPECT_EQ(sink.samples[1].stamp, 1'234);
  EXPECT_EQ(sink.reacted_at[2], 999'999'999);
  EXPECT_EQ(sink.samples[3].stamp, 1'500'000'001);
  EXPECT_EQ(summary.instants, 4u);
}

}  // namespace
}  // namespace vtb
