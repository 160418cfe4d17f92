// IO-board throughput: sample hops per second (one hop = one sample delivered over one
// connection and handled by its consumer), through the real board and scheduler.
//  - BM_Chain: a source and a chain of 10 pass-through components (10 hops per sample).
//  - BM_FanOut: a source and 8 consumers of its output (8 hops per sample).
// items_per_second = hops/s. Target (issue 2): >= 5 million hops/s on one core, small payloads.

#include <benchmark/benchmark.h>

#include <string>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/board/util_components.hpp"

namespace {

using namespace vtb;

const Registry& registry() {
  static const Registry r = [] {
    Registry reg;
    register_board_types(reg);
    return reg;
  }();
  return r;
}

std::string chain_scenario(int length) {
  std::string yaml = "seed: 1\nduration: 1\ncomponents:\n  - name: src\n    type: util.constant\n    params: {rate_hz: 1000000}\n";
  for (int i = 0; i < length; ++i) yaml += "  - name: p" + std::to_string(i) + "\n    type: util.pass\n";
  yaml += "connections:\n  - src.out -> p0.in\n";
  for (int i = 1; i < length; ++i) {
    yaml += "  - p" + std::to_string(i - 1) + ".out -> p" + std::to_string(i) + ".in\n";
  }
  return yaml;
}

std::string fanout_scenario(int consumers) {
  std::string yaml = "seed: 1\nduration: 1\ncomponents:\n  - name: src\n    type: util.constant\n    params: {rate_hz: 1000000}\n";
  for (int i = 0; i < consumers; ++i) yaml += "  - name: c" + std::to_string(i) + "\n    type: util.counter\n";
  yaml += "connections:\n";
  for (int i = 0; i < consumers; ++i) yaml += "  - src.out -> c" + std::to_string(i) + ".in\n";
  return yaml;
}

void run_board(benchmark::State& state, const std::string& yaml, int hops_per_sample) {
  const Scenario scenario = parse_scenario(yaml, "bench.yaml");
  const TimeNs sim = seconds_to_ns(0.2);  // 200 000 source samples per iteration
  std::int64_t hops = 0;
  for (auto _ : state) {
    state.PauseTiming();
    Board board(scenario, registry());
    SchedulerOptions options;
    options.duration = sim;
    state.ResumeTiming();
    Scheduler(board, options).run();
    hops += static_cast<std::int64_t>(board.get("src").outputs()[0]->published()) * hops_per_sample;
  }
  state.SetItemsProcessed(hops);
}

void BM_Chain(benchmark::State& state) { run_board(state, chain_scenario(10), 10); }
void BM_FanOut(benchmark::State& state) { run_board(state, fanout_scenario(8), 8); }

BENCHMARK(BM_Chain)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_FanOut)->Unit(benchmark::kMillisecond)->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
