// Sweep throughput: the same 8-run sweep (bench/sweep_bench.yaml) with 1 and 2 worker processes.
// The jobs:2 line reports speedup = wall time with 1 job / wall time with 2 jobs (target >= 1.8 on
// an idle 2-core machine). worker_cores = the workers' CPU time / wall time: how many cores they
// actually got (well below `jobs` on a busy machine). Each iteration starts from an empty
// directory (no resume).

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <filesystem>

#include "vtb/experiment/sweep_runner.hpp"

namespace {

namespace fs = std::filesystem;
double g_one_job_s = 0.0;

/// CPU seconds (user + system) of the finished child processes so far.
double children_cpu_s() {
  rusage usage{};
  getrusage(RUSAGE_CHILDREN, &usage);
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

void BM_Sweep(benchmark::State& state) {
  const auto jobs = static_cast<unsigned>(state.range(0));
  const auto spec = vtb::experiment::load_sweep(fs::path(VTB_SOURCE_DIR) / "bench" / "sweep_bench.yaml");
  vtb::experiment::RunnerOptions options;
  options.executable = VTB_EXECUTABLE;
  options.out_dir = fs::path(VTB_BINARY_DIR) / "bench-output" / ("sweep-jobs" + std::to_string(jobs));
  options.jobs = jobs;
  double total_s = 0.0;
  double cpu_s = 0.0;
  std::size_t runs = 0;
  for (auto _ : state) {
    fs::remove_all(options.out_dir);
    const double cpu_before = children_cpu_s();
    const auto outcome = vtb::experiment::run_sweep(spec, options);
    cpu_s += children_cpu_s() - cpu_before;
    if (outcome.progress.failed > 0) state.SkipWithError("a run of the sweep failed (see bench-output)");
    total_s += outcome.progress.wall_s;
    runs += outcome.progress.done;
  }
  const double per_iteration_s = total_s / static_cast<double>(state.iterations());
  state.counters["runs"] = static_cast<double>(runs) / static_cast<double>(state.iterations());
  state.counters["runs_per_s"] = static_cast<double>(runs) / total_s;
  // Cores the workers got on average: ~jobs on an idle machine, less when it is shared.
  state.counters["worker_cores"] = cpu_s / total_s;
  if (jobs == 1) g_one_job_s = per_iteration_s;
  else if (g_one_job_s > 0.0) state.counters["speedup"] = g_one_job_s / per_iteration_s;
}

BENCHMARK(BM_Sweep)->ArgName("jobs")->Arg(1)->Arg(2)->Iterations(1)->UseRealTime()->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
