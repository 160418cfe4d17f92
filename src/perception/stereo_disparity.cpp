#include "vtb/perception/stereo_disparity.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "vtb/core/error.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/perception/stereo_calibration.hpp"

namespace vtb::perception {

StereoDisparity::StereoDisparity(const ComponentContext& ctx)
    : Component(ctx),
      left_(input<Image>("left", InputKind::kTrigger, "left image (mono8 or rgb8)")),
      right_(input<Image>("right", InputKind::kTrigger, "right image, same stamp, size and encoding as the left")),
      disparity_out_(output<Image>("disparity", "disparity of the left image, 32FC1 in px (NaN: no estimate)")),
      valid_out_(output<Image>("valid", "mono8: 255 where matched and consistent, 0 where filled or unknown")),
      depth_out_(output<Image>("depth", "depth along the optical axis, 32FC1 in m (when the baseline is known)")),
      calibration_(param<std::string>("calibration", "")
                       .doc("stereo calibration to rectify with: an OpenCV stereo .yml/.xml, or EuRoC's mav0 "
                            "folder (cam0 = left); empty: the images are rectified already")),
      baseline_(param<double>("baseline_m", 0.0).unit("m").range(0.0, 1e3)
                    .doc("baseline for depth when there is no calibration (0: no depth output)")),
      alpha_(param<double>("rectify_alpha", 0.0).range(0.0, 1.0)
                 .doc("rectification: 0 keeps only valid pixels, 1 keeps every source pixel")) {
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
  rectifier_.reset();
  frames_checked_ = false;
  if (!calibration_.value().empty()) {
    try {
      rectifier_.emplace(read_stereo_calibration(calibration_.value()), alpha_.value());
    } catch (const InputError& e) {
      throw InputError(fmt::format("parameter calibration: {}", e.what()), std::nullopt,
                       "fix the calibration file or leave the parameter empty for rectified images");
    }
  }
}

double StereoDisparity::baseline_m() const { return rectifier_ ? rectifier_->baseline_m() : baseline_.value(); }

StereoDisparity::Result StereoDisparity::process(const cv::Mat& left, const cv::Mat& right, double fx_px) const {
  Result r;
  if (rectifier_) {
    StereoRectifier::Pair p = rectifier_->rectify(left, right);
    r.disparity = matcher_->match(p.left, p.right);
    r.left = std::move(p.left);
  } else {
    r.disparity = matcher_->match(left, right);
    r.left = left;
  }
  const double baseline = baseline_m();
  if (baseline > 0.0) {
    const double fb = (rectifier_ ? rectifier_->focal_px() : fx_px) * baseline;
    if (fb > 0.0) {
      r.depth.create(r.disparity.disparity.size(), CV_32F);
      for (int y = 0; y < r.depth.rows; ++y) {
        const auto* d = r.disparity.disparity.ptr<float>(y);
        auto* z = r.depth.ptr<float>(y);
        for (int x = 0; x < r.depth.cols; ++x) {
          z[x] = d[x] > 0.0F ? static_cast<float>(fb / d[x]) : std::numeric_limits<float>::quiet_NaN();
        }
      }
    }
  }
  return r;
}

void StereoDisparity::react(TimeNs) {
  left_.consume([&](const Sample<Image>& s) {
    if (pending_left_) ++unpaired_;
    pending_left_ = s;
  });
  right_.consume([&](const Sample<Image>& s) {
    if (pending_right_) ++unpaired_;
    pending_right_ = s;
  });
  if (!pending_left_ || !pending_right_) return;
  if (pending_left_->stamp != pending_right_->stamp) {
    // Keep the newer one: its partner may still come.
    ++unpaired_;
    if (pending_left_->stamp < pending_right_->stamp) {
      pending_left_.reset();
    } else {
      pending_right_.reset();
    }
    return;
  }
  run(*pending_left_, *pending_right_);
  pending_left_.reset();
  pending_right_.reset();
}

namespace {

PinholeCamera pinhole_of(const Image& image) {
  PinholeCamera c;
  c.width = image.width;
  c.height = image.height;
  c.fx = image.fx_px;
  c.fy = image.fy_px;
  c.cx = image.cx_px;
  c.cy = image.cy_px;
  for (std::size_t k = 0; k < image.distortion.size() && k < c.distortion.size(); ++k) c.distortion[k] = image.distortion[k];
  return c;
}

}  // namespace

void StereoDisparity::calibrate_from_frames(const Sample<Image>& left, const Sample<Image>& right) {
  frames_checked_ = true;
  if (!calibration_.value().empty() || left.frame == right.frame) return;  // a file, or rectified already
  const std::string lo = optical_frame(left.frame.name());
  const std::string ro = optical_frame(right.frame.name());
  const FrameTree& tree = frames();
  if (!tree.contains(lo) || !tree.contains(ro)) {
    throw InputError(fmt::format("{}: the left and right images are in frames '{}' and '{}', but the frame tree has "
                                 "not both optical frames ('{}', '{}') to rectify with",
                                 name(), left.frame.name(), right.frame.name(), lo, ro),
                     std::nullopt, "give the calibration parameter, or images of one frame that are rectified");
  }
  StereoCalibration c;
  c.left = pinhole_of(left.value());
  c.right = pinhole_of(right.value());
  c.T_left_right = tree.lookup(lo, ro);
  rectifier_.emplace(c, alpha_.value());
}

void StereoDisparity::run(const Sample<Image>& left, const Sample<Image>& right) {
  const Image& l = left.value();
  const Image& r = right.value();
  if (l.width != r.width || l.height != r.height || l.encoding != r.encoding) {
    throw InputError(fmt::format("{}: the left image is {}x{} {} but the right one {}x{} {}", name(), l.width,
                                 l.height, l.encoding, r.width, r.height, r.encoding));
  }
  if (!frames_checked_) calibrate_from_frames(left, right);
  const auto t0 = std::chrono::steady_clock::now();
  const Result result = process(image_view(l), image_view(r), l.fx_px);
  match_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double fx = l.fx_px, fy = l.fy_px, cx = l.cx_px, cy = l.cy_px;
  if (rectifier_) {
    fx = fy = rectifier_->focal_px();
    cx = rectifier_->cx_px();
    cy = rectifier_->cy_px();
  }
  ++pairs_;
  valid_fraction_sum_ += static_cast<double>(cv::countNonZero(result.disparity.valid)) /
                         static_cast<double>(result.disparity.valid.total());
  disparity_out_.publish(make_sample(left.stamp, left.frame, to_image(result.disparity.disparity, fx, fy, cx, cy)));
  valid_out_.publish(make_sample(left.stamp, left.frame, to_image(result.disparity.valid, fx, fy, cx, cy)));
  if (!result.depth.empty()) {
    depth_out_.publish(make_sample(left.stamp, left.frame, to_image(result.depth, fx, fy, cx, cy)));
  }
}

nlohmann::json StereoDisparity::report() const {
  return {{"pairs", pairs_},
          {"unpaired_images", unpaired_},
          {"valid_fraction", pairs_ > 0 ? valid_fraction_sum_ / static_cast<double>(pairs_) : 0.0},
          {"match_s", match_s_}};
}

}  // namespace vtb::perception
