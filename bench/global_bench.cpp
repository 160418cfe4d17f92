// Global localization against the map's size (synthetic dense stands of 200 m, 400 m, 1 km and
// 2 km, trees every ~2.5 m, map error 0.3 m; a 360-degree sensor of 15 m; the heading known to
// +-0.3 rad as from a compass): local maps every 0.5 m of driving until the estimate is converged
// within 0.5 m of the truth (at most 20).
//
//   BM_TimeToCorrectFix/SIZE/METHOD   METHOD 0 = uniform particles alone (200 000, the baseline),
//                                     1 = the candidate search (20 000 particles + candidates).
//     real_time = wall time per run (filter construction with its indices + the updates);
//     counters: updates (to the fix; 21 = none in 20), fixed (1/0), wrong (updates converged
//     > 5 m off), index_MiB (the candidate search's pair index), particles_MiB.
//   BM_TimeToCorrectFixSparse/SIZE/METHOD  sparse rocks as on Mars (SparseRocks: 40 % of the map
//                                     rocks detectable, as many small ones; 0.5 m map error), 256 m
//                                     and 1 km, no heading prior, a local map every 0.5 m for 30 m:
//                                     METHOD 0 = uniform particles (200 000), 1 = candidates on the
//                                     latest local map, 2 = candidates on a 15 m submap (20 000
//                                     particles each); a correct fix is within 1 m.
//   BM_CandidateSearch/SIZE           one search on one local map, no heading prior:
//     hypotheses_per_s (poses proposed and prefiltered), verified_per_s (refined and scored on
//     the whole local map).

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <numbers>
#include <memory>

#include "synthetic_stand.hpp"
#include "vtb/localization/candidate_search.hpp"
#include "vtb/localization/particle_filter.hpp"

using namespace vtb;
using namespace vtb::localization;
using vtb::localization::synthetic::SparseRocks;
using vtb::localization::synthetic::Stand;

namespace {

const Stand& stand(int size) {
  static std::map<int, std::unique_ptr<Stand>> stands;
  auto& s = stands[size];
  if (!s) s = std::make_unique<Stand>(static_cast<double>(size), 3);
  return *s;
}

ParticleFilterOptions options(bool candidates) {
  ParticleFilterOptions o;
  o.global_particle_count = candidates ? 20000 : 200000;
  o.tracking_particle_count = 1000;
  o.seed = 11;
  o.likelihood.clutter_density_per_m2 = 1.0 / 700.0;
  o.candidates.enabled = candidates;
  o.evidence.require_evidence = true;
  return o;
}

// A drive of `maps` steps from `start`, a local map of `scene` after each: the first update with
// a confident fix within correct_m (maps + 1 = none), and the updates with a confident fix more
// than 5 m off (until the fix when stop_at_fix, else over the whole drive).
struct Drive {
  double updates = 0, fixed = 0, wrong = 0;
};
template <class Scene>
Drive drive(ParticleFilter& f, const Scene& scene, Pose2 truth, const Pose2& step, double dt_s, int maps,
            double correct_m, bool stop_at_fix, RandomStream& rng) {
  Drive d{static_cast<double>(maps + 1), 0, 0};
  for (int k = 1; k <= maps; ++k) {
    truth = truth * step;
    f.predict(step, dt_s);
    (void)f.update(scene.observe(truth, rng));
    const auto est = f.estimate();
    const double err = std::hypot(est.pose.x - truth.x, est.pose.y - truth.y);
    if (est.confident && err > 5.0) ++d.wrong;
    if (est.confident && err <= correct_m && d.fixed == 0) {
      d.updates = k;
      d.fixed = 1;
      if (stop_at_fix) break;
    }
  }
  return d;
}

void BM_TimeToCorrectFix(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const bool candidates = state.range(1) != 0;
  const Stand& s = stand(size);
  double updates = 0, fixed = 0, wrong = 0, index_mib = 0;
  for (auto _ : state) {
    ParticleFilter f(s.map, options(candidates));
    const double e = s.extent;
    const Pose2 truth{0.45 * e, 0.55 * e, 0.7};
    f.initialize_uniform(AreaOfInterest{0, e, 0, e, 0.4, 1.0});
    RandomStream rng(21);
    const Drive d = drive(f, s, truth, Pose2{0.5, 0.0, 0.02}, 0.5, 20, 0.5, true, rng);
    updates = d.updates, fixed = d.fixed, wrong = d.wrong;
    index_mib = static_cast<double>(f.candidate_search().index_bytes()) / (1024.0 * 1024.0);
  }
  state.counters["updates"] = updates;
  state.counters["fixed"] = fixed;
  state.counters["wrong"] = wrong;
  state.counters["index_MiB"] = index_mib;
  state.counters["particles_MiB"] = static_cast<double>(options(candidates).global_particle_count) * 6 * 8 / (1024.0 * 1024.0);
  state.counters["landmarks"] = static_cast<double>(s.map.size());
}

const SparseRocks& rocks(int size) {
  static std::map<int, std::unique_ptr<SparseRocks>> scenes;
  auto& s = scenes[size];
  if (!s) s = std::make_unique<SparseRocks>(static_cast<double>(size), 0.4);
  return *s;
}

void BM_TimeToCorrectFixSparse(benchmark::State& state) {
  const int size = static_cast<int>(state.range(0));
  const int method = static_cast<int>(state.range(1));
  const SparseRocks& s = rocks(size);
  ParticleFilterOptions o;
  o.global_particle_count = method == 0 ? 200000 : 20000;
  o.tracking_particle_count = 1000;
  o.seed = 5;
  o.candidates.enabled = method > 0;
  o.candidates.query_pairs = 12;
  o.candidates.submap.length_m = method == 2 ? 15.0 : 0.0;
  o.evidence.require_evidence = true;
  o.evidence.lost_after = 20;
  constexpr int kMaps = 60;
  double updates = kMaps + 1, fixed = 0, wrong = 0, index_mib = 0;
  for (auto _ : state) {
    ParticleFilter f(s.map, o);
    const Pose2 truth{0.4 * s.extent, 0.55 * s.extent, 2.5};
    f.initialize_uniform(AreaOfInterest{0, s.extent, 0, s.extent, -std::numbers::pi, std::numbers::pi});
    RandomStream rng(3);
    const Drive d = drive(f, s, truth, Pose2{0.5, 0.0, 0.01}, 1.0, kMaps, 1.0, false, rng);
    updates = d.updates, fixed = d.fixed, wrong = d.wrong;
    index_mib = static_cast<double>(f.candidate_search().index_bytes()) / (1024.0 * 1024.0);
  }
  state.counters["updates"] = updates;
  state.counters["fixed"] = fixed;
  state.counters["wrong"] = wrong;
  state.counters["index_MiB"] = index_mib;
  state.counters["particles_MiB"] = static_cast<double>(o.global_particle_count) * 6 * 8 / (1024.0 * 1024.0);
  state.counters["landmarks"] = static_cast<double>(s.map.size());
}

void BM_CandidateSearch(benchmark::State& state) {
  const Stand& s = stand(static_cast<int>(state.range(0)));
  CandidateSearchOptions co;
  co.enabled = true;
  CandidateSearch search(s.map, co);
  const LandmarkLikelihood likelihood(s.map, options(true).likelihood);
  RandomStream rng(5);
  const auto z = likelihood.prepare(s.observe(Pose2{0.45 * s.extent, 0.55 * s.extent, 0.7}, rng));
  double hypotheses = 0, verified = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(search.search(z, likelihood, SearchWindow{}));
    hypotheses += static_cast<double>(search.last_stats().hypotheses);
    verified += static_cast<double>(search.last_stats().verified);
  }
  state.counters["hypotheses_per_s"] = benchmark::Counter(hypotheses, benchmark::Counter::kIsRate);
  state.counters["verified_per_s"] = benchmark::Counter(verified, benchmark::Counter::kIsRate);
  state.counters["hypotheses"] = hypotheses / static_cast<double>(state.iterations());
  state.counters["index_MiB"] = static_cast<double>(search.index_bytes()) / (1024.0 * 1024.0);
}

}  // namespace

BENCHMARK(BM_TimeToCorrectFix)
    ->ArgsProduct({{200, 400, 1000, 2000}, {0, 1}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_TimeToCorrectFixSparse)
    ->ArgsProduct({{256, 1024}, {0, 1, 2}})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_CandidateSearch)->Arg(200)->Arg(400)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
