#include "vtb/perception/stereo_disparity.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "vtb/core/error.hpp"

namespace vtb::perception {

StereoDisparity::StereoDisparity(const ComponentContext& ctx)
    : StereoPairComponent(ctx),
      disparity_out_(output<Image>("disparity", "disparity of the left image, 32FC1 in px (NaN: no estimate)")),
      valid_out_(output<Image>("valid", "mono8: 255 where matched and consistent, 0 where filled or unknown")),
      depth_out_(output<Image>("depth", "depth along the optical axis, 32FC1 in m (when the baseline is known)")) {
  bind("mode", options_.mode).one_of({"3way", "sgbm", "hh"})
      .doc("SGBM path scheme: 3way (fastest), sgbm (5 paths), hh (8 paths, full cost volume)");
  bind("min_disparity_px", options_.min_disparity_px).unit("px").range(-1024, 1024).doc("smallest disparity searched");
  bind("num_disparities", options_.num_disparities).range(16, 1024).doc("disparities searched (a multiple of 16)");
  bind("block_size", options_.block_size).unit("px").range(1, 11).doc("odd side of the matching block");
  bind("p1", options_.p1).range(0.0, 1e4).doc("penalty of a 1-px disparity step, per channel and block pixel");
  bind("p2", options_.p2).range(0.0, 1e4).doc("penalty of larger steps, per channel and block pixel (> p1)");
  bind("pre_filter_cap", options_.pre_filter_cap).range(1, 63).doc("clip of the x-derivative prefilter");
  bind("uniqueness_percent", options_.uniqueness_percent).range(0, 100)
      .doc("the best cost must beat the second best by this margin");
  bind("speckle_window_px", options_.speckle_window_px).unit("px").range(0, 100000)
      .doc("regions smaller than this are removed (0: no speckle filter)");
  bind("speckle_range_px", options_.speckle_range_px).unit("px").range(0, 1024)
      .doc("disparity variation within one speckle region");
  bind("min_texture", options_.min_texture).range(0.0, 255.0)
      .doc("mean |horizontal gradient| of the left image over the block (grey levels) below which a pixel has no "
           "estimate (0: off)");
  bind("lr_check", options_.lr_check).doc("left-right consistency check");
  bind("lr_max_diff_px", options_.lr_max_diff_px).unit("px").range(0, 1024)
      .doc("largest left-right disparity difference kept");
  bind("subpixel", options_.subpixel).doc("1/16-px disparities (off: whole pixels)");
  bind("pad_left", options_.pad_left).doc("pad the images so that the first num_disparities columns are matched");
  bind("fill_holes", options_.fill_holes).doc("fill pixels without an estimate from the background of their row");
}

void StereoDisparity::configure() {
  try {
    matcher_.emplace(options_);
  } catch (const InputError& e) {
    throw InputError(e.message(), std::nullopt, "fix the parameter");
  }
  StereoPairComponent::configure();
}

StereoDisparity::Result StereoDisparity::process(const cv::Mat& left, const cv::Mat& right, double fx_px) const {
  return match(rectify(left, right), (rectifier() ? rectifier()->focal_px() : fx_px) * baseline_m());
}

StereoDisparity::Result StereoDisparity::match(const StereoRectifier::Pair& pair, double fb_px_m) const {
  Result r;
  r.disparity = matcher_->match(pair.left, pair.right);
  r.left = pair.left;
  if (fb_px_m > 0.0) {
    r.depth.create(r.disparity.disparity.size(), CV_32F);
    for (int y = 0; y < r.depth.rows; ++y) {
      const auto* d = r.disparity.disparity.ptr<float>(y);
      auto* z = r.depth.ptr<float>(y);
      for (int x = 0; x < r.depth.cols; ++x) {
        z[x] = d[x] > 0.0F ? static_cast<float>(fb_px_m / d[x]) : std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
  return r;
}

void StereoDisparity::on_pair(const Sample<Image>& left, const StereoRectifier::Pair& pair, const StereoGeometry& g) {
  const auto t0 = std::chrono::steady_clock::now();
  const Result result = match(pair, g.fb_px_m);
  match_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The rectified camera has square pixels; images taken as rectified keep their own fy.
  const double fy = rectifier() ? g.fx_px : left.value().fy_px;
  valid_fraction_sum_ += static_cast<double>(cv::countNonZero(result.disparity.valid)) /
                         static_cast<double>(result.disparity.valid.total());
  disparity_out_.publish(make_sample(left.stamp, left.frame, to_image(result.disparity.disparity, g.fx_px, fy, g.cx_px, g.cy_px)));
  valid_out_.publish(make_sample(left.stamp, left.frame, to_image(result.disparity.valid, g.fx_px, fy, g.cx_px, g.cy_px)));
  if (!result.depth.empty()) {
    depth_out_.publish(make_sample(left.stamp, left.frame, to_image(result.depth, g.fx_px, fy, g.cx_px, g.cy_px)));
  }
}

nlohmann::json StereoDisparity::report() const {
  return {{"pairs", pairs()},
          {"unpaired_images", unpaired()},
          {"valid_fraction", pairs() > 0 ? valid_fraction_sum_ / static_cast<double>(pairs()) : 0.0},
          {"match_s", match_s_}};
}

}  // namespace vtb::perception
