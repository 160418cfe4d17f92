// sim.camera frame time on the default Mars world (256 m x 256 m at 0.25 m, craters, rocks;
// seed 42), from a mast 1.5 m above the terrain at the origin, looking 0.25 rad down.
//  - BM_CameraFrame/W/H/shadows/threads: one frame (rgb8) through CameraRenderer::render — the
//    rays of every pixel, Lambert shading, one shadow ray per sunlit pixel when shadows = 1.
//    Counter: s_per_frame (57.5m = 57.5 ms). Target: 640 x 480 well under 100 ms on one thread.
//  - BM_TofFrame/threads: one 160 x 120 time-of-flight frame (CameraRenderer::render_tof) from a
//    ToF camera 1 m up looking 0.35 rad down, as in scenarios/mars-camera.yaml.
//  - BM_TofModel/model/receiver_stride: that frame through one ToF error model, on 1 thread
//    (model 0 multipath, 1 flying pixels, 2 saturation, 3 noise, 4 wrap-around; receiver_stride
//    is the multipath's receiver_stride_px, 0 = its default).
// Run with --benchmark_repetitions=3 on a shared machine and read the medians.

#include <benchmark/benchmark.h>

#include "default_mars.hpp"
#include <tbb/global_control.h>

#include <memory>

#include "vtb/errors/tof_models.hpp"
#include "vtb/sensors/sim/camera.hpp"
#include "vtb/world/world.hpp"

namespace {

using namespace vtb;

const std::shared_ptr<const world::World>& mars() { return bench::default_mars(); }

void BM_CameraFrame(benchmark::State& state) {
  const auto width = static_cast<std::uint32_t>(state.range(0));
  const auto height = static_cast<std::uint32_t>(state.range(1));
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(3)));
  const sim::CameraRenderer renderer(width, height, 0.5 * width / std::tan(0.5 * 1.0472), "rgb8", 0.05, 500.0);
  sim::CameraShading shading;
  shading.sun_world = Vec3(0.54, -0.54, 0.64).normalized();
  shading.shadows = state.range(2) != 0;
  for (auto& t : shading.tint_rgb) t = {1.3, 0.95, 0.7};
  const Isometry3 T = Isometry3(Eigen::Translation3d(0.0, 0.0, mars()->height_at(0.0, 0.0) + 1.5)) *
                      Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(0.25, Vec3::UnitY());
  std::uint64_t frames = 0;
  for (auto _ : state) {
    auto frame = renderer.render(mars()->scene(), T, shading, false);
    benchmark::DoNotOptimize(frame.image.data.data());
    ++frames;
  }
  // Seconds per frame (kInvert of a rate): printed with an SI prefix, e.g. 57.5m = 57.5 ms.
  state.counters["s_per_frame"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_CameraFrame)
    ->ArgNames({"w", "h", "shadows", "threads"})
    ->Args({640, 480, 1, 1})
    ->Args({640, 480, 0, 1})
    ->Args({640, 480, 1, 2})
    ->Args({320, 240, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

sim::TofShading tof_shading() {
  sim::TofShading s;
  s.sun_world = Vec3(0.54, -0.54, 0.64).normalized();
  return s;
}

const sim::CameraRenderer& tof_renderer() {
  static const sim::CameraRenderer r(160, 120, 80.0 / std::tan(0.5 * 0.6981317007977318), "mono8", 0.1, 40.0);
  return r;
}

Isometry3 tof_pose() {
  return Isometry3(Eigen::Translation3d(0.0, 0.0, mars()->height_at(0.0, 0.0) + 1.0)) *
         Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(0.35, Vec3::UnitY());
}

void BM_TofFrame(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto frame = tof_renderer().render_tof(mars()->scene(), tof_pose(), tof_shading());
    benchmark::DoNotOptimize(frame.distance.data.data());
  }
}
BENCHMARK(BM_TofFrame)->ArgNames({"threads"})->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

template <class Model>
std::unique_ptr<errors::TofErrorModel> tof_model(const nlohmann::json& params = nlohmann::json::object()) {
  auto m = std::make_unique<Model>(ComponentContext{"model", "bench", 42, nullptr});
  for (const auto& [key, value] : params.items()) m->find_param(key)->set_json(value);
  m->configure();
  m->start(0);
  return m;
}

void BM_TofModel(benchmark::State& state) {
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
  const auto in = make_sample(0, Frame("tof"), tof_renderer().render_tof(mars()->scene(), tof_pose(), tof_shading()));
  std::unique_ptr<errors::TofErrorModel> model;
  switch (state.range(0)) {
    case 0:
      model = state.range(1) > 0 ? tof_model<errors::TofMultipath>({{"receiver_stride_px", state.range(1)}})
                                 : tof_model<errors::TofMultipath>();
      break;
    case 1: model = tof_model<errors::TofFlyingPixels>(); break;
    case 2: model = tof_model<errors::TofSaturation>(); break;
    case 3: model = tof_model<errors::TofNoise>(); break;
    default: model = tof_model<errors::TofWrapAround>(); break;
  }
  for (auto _ : state) {
    auto out = model->process(in);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_TofModel)
    ->ArgNames({"model", "receiver_stride"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({3, 0})
    ->Args({4, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
