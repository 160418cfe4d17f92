// Laser sensor throughput against bare Embree, on the default Mars world (256 m x 256 m at 0.25 m,
// craters, rocks; seed 42), from a mast 1.6 m above the terrain at the origin.
//  - BM_Laser3D/threads:N: a 16 x 900 spinning scan through the sim.laser_3d component (rays built
//    from the pose, batch cast through world::Scene with oneTBB, LaserScan filled) and the same
//    rays through a minimal bare rtcIntersect1 loop (prebuilt RTCRayHit, the same TBB split), in
//    the same run, interleaved scan by scan. Counters: component_rays_per_s, embree_rays_per_s,
//    ratio_to_embree = component / bare. Targets: ratio >= 0.9 on one thread; >= 1.8x speed-up of
//    component_rays_per_s from 1 to 2 threads.
//  - BM_Laser2D: a 721-beam planar scan (one thread: below the parallel threshold), same counters.
// Run with --benchmark_repetitions=3 on a shared machine and read the medians.

#include <benchmark/benchmark.h>

#include "default_mars.hpp"
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <memory>
#include <vector>

#include "vtb/sensors/sim/laser.hpp"
#include "vtb/world/world.hpp"

namespace {

using namespace vtb;
using Clock = std::chrono::steady_clock;

const std::shared_ptr<const world::World>& mars() { return bench::default_mars(); }

Resources& resources() {
  static Resources r = [] {
    Resources res;
    res.put(mars());
    return res;
  }();
  return r;
}

Isometry3 mast_pose() {
  Isometry3 T = Isometry3::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  T.translation() = Vec3(0.0, 0.0, mars()->height_at(0.0, 0.0) + 1.6);
  return T;
}

std::vector<RTCRayHit> bare_rays(const sim::BeamPattern& pattern, const Isometry3& T, float max_range) {
  std::vector<RTCRayHit> rays(pattern.size());
  const Vec3 o = T.translation();
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const Vec3 d = T.linear() * pattern.direction[i];
    RTCRayHit& r = rays[i];
    r = RTCRayHit{};
    r.ray.org_x = static_cast<float>(o.x());
    r.ray.org_y = static_cast<float>(o.y());
    r.ray.org_z = static_cast<float>(o.z());
    r.ray.dir_x = static_cast<float>(d.x());
    r.ray.dir_y = static_cast<float>(d.y());
    r.ray.dir_z = static_cast<float>(d.z());
    r.ray.tnear = 0.0F;
    r.ray.tfar = max_range;
    r.ray.mask = 0xFFFFFFFFU;
    r.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    r.hit.primID = RTC_INVALID_GEOMETRY_ID;
    r.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  }
  return rays;
}

// The bare loop: copy the prepared ray, intersect, keep the hit distance (so nothing is optimized away).
void bare_cast(RTCScene scene, const std::vector<RTCRayHit>& prepared, std::vector<float>& tfar, std::size_t min_parallel,
               std::size_t grain) {
  auto body = [&](std::size_t begin, std::size_t end) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (std::size_t i = begin; i < end; ++i) {
      RTCRayHit rh = prepared[i];
      rtcIntersect1(scene, &context, &rh);
      tfar[i] = rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? -1.0F : rh.ray.tfar;
    }
  };
  if (prepared.size() < min_parallel) {
    body(0, prepared.size());
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, prepared.size(), grain),
                    [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

template <class Laser>
void run_laser(benchmark::State& state, Laser& laser, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  const Isometry3 T = mast_pose();
  const auto& pattern = laser.pattern();
  const float max_range = static_cast<float>(laser.find_param("max_range_m")->value_json().template get<double>());
  const std::vector<RTCRayHit> prepared = bare_rays(pattern, T, max_range);
  std::vector<float> tfar(prepared.size());
  const world::SceneOptions scene_options{};
  RTCScene scene = mars()->scene().raw();
  double component_s = 0.0;
  double bare_s = 0.0;
  std::size_t returns = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    const LaserScan scan = laser.scan_from(T);
    const auto t1 = Clock::now();
    bare_cast(scene, prepared, tfar, scene_options.parallel_min_rays, scene_options.grain_rays);
    const auto t2 = Clock::now();
    benchmark::DoNotOptimize(scan.range_m.data());
    benchmark::DoNotOptimize(tfar.data());
    component_s += std::chrono::duration<double>(t1 - t0).count();
    bare_s += std::chrono::duration<double>(t2 - t1).count();
    returns = 0;
    for (float r : scan.range_m) returns += std::isfinite(r) ? 1 : 0;
  }
  const double rays = static_cast<double>(pattern.size()) * static_cast<double>(state.iterations());
  state.counters["component_rays_per_s"] = rays / component_s;
  state.counters["embree_rays_per_s"] = rays / bare_s;
  state.counters["ratio_to_embree"] = bare_s / component_s;
  state.counters["beams"] = static_cast<double>(pattern.size());
  state.counters["returns"] = static_cast<double>(returns);
  state.counters["threads"] = threads;
}

void BM_Laser3D(benchmark::State& state) {
  sim::Laser3D laser(ComponentContext{"lidar", "sim.laser_3d", 42, &resources()});
  laser.find_param("layers")->set_json(16);
  laser.find_param("columns")->set_json(900);
  laser.find_param("max_range_m")->set_json(100.0);
  laser.configure();
  run_laser(state, laser, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_Laser3D)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Laser2D(benchmark::State& state) {
  sim::Laser2D laser(ComponentContext{"laser", "sim.laser_2d", 42, &resources()});
  laser.find_param("beams")->set_json(721);
  laser.find_param("max_range_m")->set_json(30.0);
  laser.configure();
  run_laser(state, laser, 1);
}
BENCHMARK(BM_Laser2D)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
