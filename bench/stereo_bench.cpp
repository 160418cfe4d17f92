// The stereo chain on the default Mars world (256 m x 256 m at 0.25 m, seed 42): a 640 x 480 mono8
// navigation pair (hfov 0.8 rad, baseline 0.3 m, barrel distortion k1 -0.1, textured surfaces,
// shadows) from a mast 1.5 m above the terrain at the origin, looking 0.3 rad down; 128
// disparities. Per thread count (1, 2; oneTBB for the renderer, cv::setNumThreads for OpenCV):
//  - BM_StereoRender: both images through CameraRenderer::render (texture 0: plain materials).
//  - BM_StereoRectify: StereoRectifier::rectify (remap of both, maps made once).
//  - BM_StereoDisparity: the disparity stage (StereoMatcher::match with the component defaults
//    and 128 disparities: padding, SGBM 3-way, texture check, hole filling).
//  - BM_StereoStageVsOpenCv: in one loop, the stage and OpenCV's StereoSGBM::compute alone on the
//    same rectified images with the same SGBM settings, alternately. Counters: stage_s, opencv_s,
//    opencv_padded_s (OpenCV on images padded as the stage pads them), stage_unpadded_s (the
//    stage with pad_left off) and the ratios speed_vs_opencv = opencv_s / stage_s,
//    speed_vs_opencv_padded = opencv_padded_s / stage_s, unpadded_speed_vs_opencv =
//    opencv_s / stage_unpadded_s.
//  - BM_StereoRockDetector, BM_StereoTreeDetector: each detector (component defaults, rocks within
//    15 m) on the pair's disparity (filled pixels taken as unknown), the camera 1.5 m up and 0.3
//    rad down in base_link. Counter: landmarks.
//  - BM_StereoChain: render + rectify + disparity + both detectors, one pair (the chain).
// Counters s_per_pair: seconds per pair (printed with SI prefixes: 57.5m = 57.5 ms).
// Run with --benchmark_repetitions=3 on a shared machine and read the medians.

#include <benchmark/benchmark.h>

#include "default_mars.hpp"
#include <tbb/global_control.h>

#include <chrono>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "vtb/perception/stereo_disparity.hpp"
#include "vtb/perception/stereo_matcher.hpp"
#include "vtb/perception/stereo_rectifier.hpp"
#include "vtb/perception/stereo_rock_detector.hpp"
#include "vtb/perception/stereo_tree_detector.hpp"
#include "vtb/sensors/sim/camera.hpp"
#include "vtb/sensors/sim/mounted.hpp"
#include "vtb/world/world.hpp"

namespace {

using namespace vtb;

constexpr std::uint32_t kWidth = 640;
constexpr std::uint32_t kHeight = 480;
constexpr double kBaseline = 0.3;

const std::shared_ptr<const world::World>& mars() { return bench::default_mars(); }

sim::CameraIntrinsics intrinsics() {
  sim::CameraIntrinsics c = sim::CameraIntrinsics::centred(kWidth, kHeight, 0.5 * kWidth / std::tan(0.4));
  c.distortion = {-0.1, 0.0, 0.0, 0.0, 0.0};
  return c;
}

sim::CameraShading shading() {
  sim::CameraShading s;
  s.sun_world = Vec3(0.54, -0.54, 0.64).normalized();
  for (auto& t : s.tint_rgb) t = {1.3, 0.95, 0.7};
  s.texture.contrast = 0.5;
  s.texture.seed = 42;
  return s;
}

const sim::CameraRenderer& renderer() {
  static const sim::CameraRenderer r(intrinsics(), "mono8", 0.05, 500.0);
  return r;
}

Isometry3 left_pose() {
  return Isometry3(Eigen::Translation3d(0.0, 0.0, mars()->height_at(0.0, 0.0) + 1.5)) *
         Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(0.3, Vec3::UnitY());
}

Isometry3 T_left_right() {
  Isometry3 T = Isometry3::Identity();
  T.translation() = Vec3(0.0, -kBaseline, 0.0);
  return T;
}

struct RawPair {
  cv::Mat left, right;
};
RawPair render_pair(const sim::CameraShading& s = shading()) {
  const auto l = renderer().render(mars()->scene(), left_pose(), s, false);
  const auto r = renderer().render(mars()->scene(), left_pose() * T_left_right(), s, false);
  return {image_view(l.image).clone(), image_view(r.image).clone()};
}

const perception::StereoRectifier& rectifier() {
  static const perception::StereoRectifier r = [] {
    const sim::CameraIntrinsics c = intrinsics();
    perception::PinholeCamera cam{c.width, c.height, c.fx_px, c.fy_px, c.cx_px, c.cy_px, c.distortion};
    perception::StereoCalibration calibration{cam, cam, Isometry3::Identity()};
    calibration.T_left_right.translation() = Vec3(kBaseline, 0.0, 0.0);  // optical x: to the right
    return perception::StereoRectifier(calibration);
  }();
  return r;
}

perception::StereoMatcherOptions options() {
  perception::StereoMatcherOptions o;
  o.num_disparities = 128;
  return o;
}

const perception::StereoRectifier::Pair& rectified() {
  static const perception::StereoRectifier::Pair p = [] {
    const RawPair raw = render_pair();
    return rectifier().rectify(raw.left, raw.right);
  }();
  return p;
}

struct Threads {
  explicit Threads(std::int64_t n)
      : tbb_(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(n)) {
    cv::setNumThreads(static_cast<int>(n));
  }
  ~Threads() { cv::setNumThreads(-1); }
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;

 private:
  tbb::global_control tbb_;
};

void per_pair(benchmark::State& state, std::uint64_t pairs) {
  state.counters["s_per_pair"] =
      benchmark::Counter(static_cast<double>(pairs), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_StereoRender(benchmark::State& state) {
  (void)mars();
  const Threads threads(state.range(0));
  sim::CameraShading s = shading();
  if (state.range(1) == 0) s.texture.contrast = 0.0;
  std::uint64_t pairs = 0;
  for (auto _ : state) {
    RawPair p = render_pair(s);
    benchmark::DoNotOptimize(p.left.data);
    ++pairs;
  }
  per_pair(state, pairs);
}

void BM_StereoRectify(benchmark::State& state) {
  const RawPair raw = render_pair();
  const Threads threads(state.range(0));
  std::uint64_t pairs = 0;
  for (auto _ : state) {
    auto p = rectifier().rectify(raw.left, raw.right);
    benchmark::DoNotOptimize(p.left.data);
    ++pairs;
  }
  per_pair(state, pairs);
}

/// The rectified left camera's optical frame in base_link (the mast's pitch; base_link on the
/// terrain under it, facing the camera's way).
Isometry3 T_base_optical() {
  return sim::mount_transform(0.0, 0.0, 1.5, 0.0, 0.3, 0.0) * sim::CameraSensor::T_sensor_optical();
}

perception::StereoGeometry geometry() {
  const auto& r = rectifier();
  return {r.focal_px(), r.cx_px(), r.cy_px(), r.focal_px() * r.baseline_m()};
}

/// The disparity with the pixels the stage filled taken as unknown (as the detectors get it).
cv::Mat measured(const perception::Disparity& d) {
  cv::Mat m = d.disparity.clone();
  m.setTo(std::numeric_limits<float>::quiet_NaN(), d.valid == 0);
  return m;
}

const cv::Mat& pair_disparity() {
  static const cv::Mat m = measured(perception::StereoMatcher(options()).match(rectified().left, rectified().right));
  return m;
}

/// One detector on the pair's disparity; `detect` returns the number of landmarks.
template <class Detect>
void detector_bench(benchmark::State& state, const Detect& detect) {
  const cv::Mat& d = pair_disparity();
  const Threads threads(state.range(0));
  std::uint64_t pairs = 0;
  std::size_t found = 0;
  for (auto _ : state) {
    found = detect(d);
    ++pairs;
  }
  per_pair(state, pairs);
  state.counters["landmarks"] = static_cast<double>(found);
}

void BM_StereoRockDetector(benchmark::State& state) {
  detector_bench(state, [](const cv::Mat& d) {
    return perception::detect_stereo_rocks(d, geometry(), T_base_optical(), perception::StereoRockDetectorOptions{}).size();
  });
}

void BM_StereoTreeDetector(benchmark::State& state) {
  detector_bench(state, [](const cv::Mat& d) {
    return perception::detect_stereo_trees(d, geometry(), T_base_optical(), perception::StereoTreeDetectorOptions{})
        .landmarks.size();
  });
}

void BM_StereoDisparity(benchmark::State& state) {
  const auto& p = rectified();
  const perception::StereoMatcher matcher(options());
  const Threads threads(state.range(0));
  std::uint64_t pairs = 0;
  double matched = 0.0;
  for (auto _ : state) {
    const perception::Disparity d = matcher.match(p.left, p.right);
    matched = static_cast<double>(cv::countNonZero(d.valid)) / static_cast<double>(d.valid.total());
    ++pairs;
  }
  per_pair(state, pairs);
  state.counters["matched_fraction"] = matched;
}

void BM_StereoStageVsOpenCv(benchmark::State& state) {
  const auto& p = rectified();
  const perception::StereoMatcherOptions o = options();
  const perception::StereoMatcher matcher(o);
  const Threads threads(state.range(0));
  const int area = o.block_size * o.block_size;
  const cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
      o.min_disparity_px, o.num_disparities, o.block_size, static_cast<int>(o.p1 * area),
      static_cast<int>(o.p2 * area), o.lr_max_diff_px, o.pre_filter_cap, o.uniqueness_percent, o.speckle_window_px,
      o.speckle_range_px, cv::StereoSGBM::MODE_SGBM_3WAY);
  cv::Mat lp, rp;
  cv::copyMakeBorder(p.left, lp, 0, 0, o.num_disparities, 0, cv::BORDER_REPLICATE);
  cv::copyMakeBorder(p.right, rp, 0, 0, o.num_disparities, 0, cv::BORDER_REPLICATE);
  using Clock = std::chrono::steady_clock;
  perception::StereoMatcherOptions unpadded = o;
  unpadded.pad_left = false;
  const perception::StereoMatcher matcher_unpadded(unpadded);
  double stage_s = 0.0, opencv_s = 0.0, padded_s = 0.0, unpadded_s = 0.0;
  std::uint64_t n = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    const perception::Disparity d = matcher.match(p.left, p.right);
    benchmark::DoNotOptimize(d.disparity.data);
    auto t1 = Clock::now();
    cv::Mat bare;
    sgbm->compute(p.left, p.right, bare);
    benchmark::DoNotOptimize(bare.data);
    auto t2 = Clock::now();
    cv::Mat padded;
    sgbm->compute(lp, rp, padded);
    benchmark::DoNotOptimize(padded.data);
    auto t3 = Clock::now();
    const perception::Disparity u = matcher_unpadded.match(p.left, p.right);
    benchmark::DoNotOptimize(u.disparity.data);
    auto t4 = Clock::now();
    unpadded_s += std::chrono::duration<double>(t4 - t3).count();
    stage_s += std::chrono::duration<double>(t1 - t0).count();
    opencv_s += std::chrono::duration<double>(t2 - t1).count();
    padded_s += std::chrono::duration<double>(t3 - t2).count();
    ++n;
  }
  const double k = 1.0 / static_cast<double>(n);
  state.counters["stage_s"] = stage_s * k;
  state.counters["opencv_s"] = opencv_s * k;
  state.counters["opencv_padded_s"] = padded_s * k;
  state.counters["speed_vs_opencv"] = opencv_s / stage_s;
  state.counters["speed_vs_opencv_padded"] = padded_s / stage_s;
  state.counters["stage_unpadded_s"] = unpadded_s * k;
  state.counters["unpadded_speed_vs_opencv"] = opencv_s / unpadded_s;
}

void BM_StereoChain(benchmark::State& state) {
  (void)mars();
  (void)rectifier();
  const perception::StereoMatcher matcher(options());
  const Threads threads(state.range(0));
  std::uint64_t pairs = 0;
  for (auto _ : state) {
    const RawPair raw = render_pair();
    const auto p = rectifier().rectify(raw.left, raw.right);
    const cv::Mat d = measured(matcher.match(p.left, p.right));
    benchmark::DoNotOptimize(
        perception::detect_stereo_rocks(d, geometry(), T_base_optical(), perception::StereoRockDetectorOptions{}).size());
    benchmark::DoNotOptimize(
        perception::detect_stereo_trees(d, geometry(), T_base_optical(), perception::StereoTreeDetectorOptions{})
            .landmarks.size());
    ++pairs;
  }
  per_pair(state, pairs);
}

#define VTB_STEREO_BENCH(name) \
  BENCHMARK(name)->ArgNames({"threads"})->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()
BENCHMARK(BM_StereoRender)
    ->ArgNames({"threads", "texture"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
VTB_STEREO_BENCH(BM_StereoRectify);
VTB_STEREO_BENCH(BM_StereoDisparity);
VTB_STEREO_BENCH(BM_StereoStageVsOpenCv);
VTB_STEREO_BENCH(BM_StereoRockDetector);
VTB_STEREO_BENCH(BM_StereoTreeDetector);
VTB_STEREO_BENCH(BM_StereoChain);

}  // namespace

BENCHMARK_MAIN();
