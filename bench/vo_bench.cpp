// Stereo visual odometry (perception::StereoVo, default options) on the default Mars world (seed
// 42): 21 rendered 640 x 480 mono8 pairs (hfov 0.8 rad, 0.3 m baseline, no distortion, so they are
// rectified as they come; textured surfaces, shadows) from a mast 1.5 m above the terrain looking
// 0.3 rad down, driving 0.2 m per frame and turning 0.01 rad per frame. Rendering is done before
// the timing. On one thread (oneTBB and OpenCV):
//  - BM_StereoVo: StereoVo::process per frame, the sequence in a loop (a fresh VO at each pass,
//    so one frame in 21 is a start). Counters s_per_frame, and over one pass translation_drift_pct
//    (end-point error over the 4 m driven) and inliers (mean).
//  - BM_OpenCvPieces: the baseline, OpenCV's own pieces on the same frames: goodFeaturesToTrack
//    (the same settings) on the previous left image, the pyramids, pyramidal Lucas-Kanade forward,
//    and solvePnPRansac (the same threshold and iterations) with the features' 3D points from the
//    previous frame's true depth. Counter s_per_frame.
// The target: VO <= 30 ms per 640 x 480 frame on one thread (not counting disparity).

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "default_mars.hpp"
#include "vtb/perception/stereo_vo.hpp"
#include "vtb/sensors/image_mat.hpp"
#include "vtb/sensors/sim/camera.hpp"
#include "vtb/world/world.hpp"

namespace {

using namespace vtb;

constexpr std::uint32_t kWidth = 640;
constexpr std::uint32_t kHeight = 480;
constexpr double kBaseline = 0.3;
constexpr int kFrames = 21;

const std::shared_ptr<const world::World>& mars() { return bench::default_mars(); }

struct Sequence {
  std::vector<cv::Mat> left, right, depth;
  std::vector<Isometry3> T_world_optical;
  perception::StereoGeometry rig;
};

const Sequence& sequence() {
  static const Sequence s = [] {
    const tbb::global_control all(tbb::global_control::max_allowed_parallelism, 2);
    const sim::CameraIntrinsics c = sim::CameraIntrinsics::centred(kWidth, kHeight, 0.5 * kWidth / std::tan(0.4));
    const sim::CameraRenderer renderer(c, "mono8", 0.05, 500.0);
    sim::CameraShading shading;
    shading.sun_world = Vec3(0.54, -0.54, 0.64).normalized();
    for (auto& t : shading.tint_rgb) t = {1.3, 0.95, 0.7};
    shading.texture.contrast = 0.5;
    shading.texture.wavelength_m = 0.1;
    shading.texture.seed = 42;
    Isometry3 T_right = Isometry3::Identity();
    T_right.translation() = Vec3(0.0, -kBaseline, 0.0);
    Sequence seq;
    seq.rig = perception::StereoGeometry{c.fx_px, c.cx_px, c.cy_px, c.fx_px * kBaseline};
    const Isometry3 T_sensor_optical = sim::CameraSensor::T_sensor_optical();
    for (int k = 0; k < kFrames; ++k) {
      const double yaw = 0.3 + 0.01 * k;
      const Vec3 xy(0.2 * k * std::cos(0.3), 0.2 * k * std::sin(0.3), 0.0);
      const Isometry3 T = Isometry3(Eigen::Translation3d(xy.x(), xy.y(), mars()->height_at(xy.x(), xy.y()) + 1.5)) *
                          Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(0.3, Vec3::UnitY());
      const auto l = renderer.render(mars()->scene(), T, shading, sim::CameraRenderer::Parts{true, false});
      const auto r = renderer.render(mars()->scene(), T * T_right, shading, false);
      seq.left.push_back(image_view(l.image).clone());
      seq.right.push_back(image_view(r.image).clone());
      seq.depth.push_back(image_view(*l.depth, "32FC1").clone());
      seq.T_world_optical.push_back(T * T_sensor_optical);
    }
    return seq;
  }();
  return s;
}

void per_frame(benchmark::State& state, std::uint64_t frames) {
  state.counters["s_per_frame"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_StereoVo(benchmark::State& state) {
  const Sequence& s = sequence();
  const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  cv::setNumThreads(1);
  // One pass for the figures.
  {
    perception::StereoVo vo(perception::StereoVoOptions{}, s.rig);
    Isometry3 pose = Isometry3::Identity();
    double inliers = 0.0;
    for (int k = 0; k < kFrames; ++k) {
      const auto r = vo.process(s.left[static_cast<std::size_t>(k)], s.right[static_cast<std::size_t>(k)]);
      if (k > 0) pose = pose * r.T_prev_curr;
      inliers += r.inliers;
    }
    const Isometry3 truth = s.T_world_optical.front().inverse() * s.T_world_optical.back();
    const double driven = 0.2 * (kFrames - 1);
    state.counters["translation_drift_pct"] = 100.0 * (pose.translation() - truth.translation()).norm() / driven;
    state.counters["inliers"] = inliers / (kFrames - 1);
  }
  std::optional<perception::StereoVo> vo;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    const auto k = static_cast<std::size_t>(frames % kFrames);
    if (k == 0) vo.emplace(perception::StereoVoOptions{}, s.rig);
    benchmark::DoNotOptimize(vo->process(s.left[k], s.right[k]));
    ++frames;
  }
  per_frame(state, frames);
  cv::setNumThreads(-1);
}

void BM_OpenCvPieces(benchmark::State& state) {
  const Sequence& s = sequence();
  const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  cv::setNumThreads(1);
  const perception::StereoVoOptions o;
  const cv::Size window(o.klt_window_px, o.klt_window_px);
  const cv::Matx33d K(s.rig.fx_px, 0.0, s.rig.cx_px, 0.0, s.rig.fx_px, s.rig.cy_px, 0.0, 0.0, 1.0);
  std::uint64_t frames = 0;
  for (auto _ : state) {
    const auto k = static_cast<std::size_t>(1 + frames % (kFrames - 1));
    std::vector<cv::Point2f> corners;
    cv::goodFeaturesToTrack(s.left[k - 1], corners, o.max_features, o.quality_level, o.min_distance_px);
    std::vector<cv::Mat> previous, current;
    cv::buildOpticalFlowPyramid(s.left[k - 1], previous, window, o.klt_levels);
    cv::buildOpticalFlowPyramid(s.left[k], current, window, o.klt_levels);
    std::vector<cv::Point2f> next;
    std::vector<std::uint8_t> ok;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(previous, current, corners, next, ok, err, window, o.klt_levels);
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (std::size_t i = 0; i < corners.size(); ++i) {
      const float z = s.depth[k - 1].at<float>(static_cast<int>(corners[i].y), static_cast<int>(corners[i].x));
      if (ok[i] == 0 || !std::isfinite(z)) continue;
      object.emplace_back((corners[i].x - s.rig.cx_px) * z / s.rig.fx_px, (corners[i].y - s.rig.cy_px) * z / s.rig.fx_px, z);
      image.emplace_back(next[i].x, next[i].y);
    }
    cv::Mat rvec, tvec;
    std::vector<int> inliers;
    cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, o.ransac_iterations,
                       static_cast<float>(o.ransac_reprojection_px), 0.999, inliers);
    benchmark::DoNotOptimize(tvec.data);
    ++frames;
  }
  per_frame(state, frames);
  cv::setNumThreads(-1);
}

BENCHMARK(BM_StereoVo)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OpenCvPieces)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
