#include "vtb/perception/stereo_pair_input.hpp"

#include <fmt/format.h>

#include "vtb/board/frames.hpp"
#include "vtb/core/error.hpp"
#include "vtb/perception/stereo_calibration.hpp"

namespace vtb::perception {

StereoPairComponent::StereoPairComponent(const ComponentContext& ctx)
    : Component(ctx),
      left_(input<Image>("left", InputKind::kTrigger, "left image (mono8 or rgb8)")),
      right_(input<Image>("right", InputKind::kTrigger, "right image, same stamp, size and encoding as the left")),
      calibration_(param<std::string>("calibration", "")
                       .doc("stereo calibration to rectify with: an OpenCV stereo .yml/.xml, or EuRoC's mav0 "
                            "folder (cam0 = left); empty: the images are rectified already")),
      baseline_(param<double>("baseline_m", 0.0).unit("m").range(0.0, 1e3)
                    .doc("baseline of pairs that come rectified (no calibration, both images in one frame); 0: "
                         "unknown (the disparity stage then has no depth output, the VO refuses the pair)")),
      alpha_(param<double>("rectify_alpha", 0.0).range(0.0, 1.0)
                 .doc("rectification: 0 keeps only valid pixels, 1 keeps every source pixel")) {}

void StereoPairComponent::configure() {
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

double StereoPairComponent::baseline_m() const { return rectifier_ ? rectifier_->baseline_m() : baseline_.value(); }

StereoRectifier::Pair StereoPairComponent::rectify(const cv::Mat& left, const cv::Mat& right) const {
  if (rectifier_) return rectifier_->rectify(left, right);
  return StereoRectifier::Pair{left, right};
}

void StereoPairComponent::react(TimeNs) {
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

void StereoPairComponent::calibrate_from_frames(const Sample<Image>& left, const Sample<Image>& right) {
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

void StereoPairComponent::run(const Sample<Image>& left, const Sample<Image>& right) {
  const Image& l = left.value();
  const Image& r = right.value();
  if (l.width != r.width || l.height != r.height || l.encoding != r.encoding) {
    throw InputError(fmt::format("{}: the left image is {}x{} {} but the right one {}x{} {}", name(), l.width,
                                 l.height, l.encoding, r.width, r.height, r.encoding));
  }
  if (!frames_checked_) calibrate_from_frames(left, right);
  StereoGeometry g{l.fx_px, l.cx_px, l.cy_px, l.fx_px * baseline_m()};
  if (rectifier_) g = StereoGeometry{rectifier_->focal_px(), rectifier_->cx_px(), rectifier_->cy_px(),
                                     rectifier_->focal_px() * rectifier_->baseline_m()};
  ++pairs_;
  on_pair(left, rectify(image_view(l), image_view(r)), g);
}

}  // namespace vtb::perception
