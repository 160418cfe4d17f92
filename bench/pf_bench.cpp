// Likelihood evaluations of the Visual GPS particle filter: 10 000 particles x 20 observations
// against a 10 000-landmark map (three classes over 1 km x 1 km, sizes known), with 1 and 2
// threads. items_per_second = particle-observation evaluations per second.

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include <tbb/global_control.h>

#include "vtb/core/geometry.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/likelihood.hpp"

using namespace vtb;
using namespace vtb::localization;

namespace {

struct Scene {
  LandmarkMap map;
  LocalLandmarkMap local;
  std::vector<double> x, y, theta;

  Scene() {
    RandomStream rng(1);
    const char* classes[] = {"tree", "rock", "crater"};
    for (std::uint32_t i = 0; i < 10000; ++i)
      map.add(i, classes[i % 3], rng.uniform(0, 1000), rng.uniform(0, 1000), 0, rng.uniform(0.2, 2.0), 0, 0.8);
    // 20 observations of the landmarks nearest to a pose in the middle (then noise).
    const Pose2 truth{500, 500, 0.7};
    const Pose2 inv = truth.inverse();
    std::vector<std::pair<double, std::size_t>> by_distance;
    for (std::size_t i = 0; i < map.size(); ++i)
      by_distance.push_back({std::hypot(map[i].x - truth.x, map[i].y - truth.y), i});
    std::partial_sort(by_distance.begin(), by_distance.begin() + 20, by_distance.end());
    for (int k = 0; k < 20; ++k) {
      const auto& l = map[by_distance[static_cast<std::size_t>(k)].second];
      const Vec2 p = inv * Vec2(l.x + 0.5 * rng.normal(), l.y + 0.5 * rng.normal());
      auto o = LocalLandmark::at(l.class_id, p.x(), p.y(), 0.3);
      o.diameter = l.diameter * (1.0 + 0.1 * rng.normal());
      local.push_back(o);
    }
    for (int i = 0; i < 10000; ++i) {
      x.push_back(truth.x + 2.0 * rng.normal());
      y.push_back(truth.y + 2.0 * rng.normal());
      theta.push_back(truth.theta + 0.05 * rng.normal());
    }
  }
};

void BM_LikelihoodEvaluations(benchmark::State& state) {
  static const Scene scene;
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const LandmarkLikelihood model(scene.map, LikelihoodOptions{});
  const auto z = model.prepare(scene.local);
  std::vector<double> out(scene.x.size());
  for (auto _ : state) {
    model.log_likelihoods(z, scene.x, scene.y, scene.theta, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(out.size() * z.size()));
  state.counters["threads"] = static_cast<double>(state.range(0));
}

}  // namespace

BENCHMARK(BM_LikelihoodEvaluations)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
