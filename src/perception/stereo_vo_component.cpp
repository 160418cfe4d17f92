#include "vtb/perception/stereo_vo_component.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "vtb/board/frames.hpp"
#include "vtb/board/pose3d.hpp"
#include "vtb/core/error.hpp"

namespace vtb::perception {

namespace {

Pose3DWithCovariance to_pose(const Isometry3& T, const Mat6& covariance) {
  Pose3DWithCovariance p = to_pose3d(T);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) p.covariance[static_cast<std::size_t>(6 * r + c)] = covariance(r, c);
  }
  return p;
}

double yaw_of(const Isometry3& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

}  // namespace

StereoVoComponent::StereoVoComponent(const ComponentContext& ctx)
    : StereoPairComponent(ctx),
      odometry_in_(input<Odometry>("prior_odometry", InputKind::kPassive,
                                   "optional: wheel (or other) odometry whose motion between pairs starts the tracking",
                                   4096)),
      motion_(output<Pose3DWithCovariance>("motion", "base_link's motion since the previous tracked pair, with covariance",
                                           std::string(kBaseLinkFrame))),
      pose_(output<Pose3DWithCovariance>("pose", "base_link's pose composed from the motions, frame <name>_odom",
                                         ctx.name + "_odom")),
      odometry_(output<Odometry>("odometry", "the pose in the plane, speed, yaw rate and path length, frame <name>_odom",
                                 ctx.name + "_odom")) {
  bind("max_features", options_.max_features).range(10, 100000).doc("corners per keyframe");
  bind("quality_level", options_.quality_level).range(1e-6, 0.999)
      .doc("Shi-Tomasi: corner strength relative to the strongest");
  bind("min_distance_px", options_.min_distance_px).unit("px").range(1.0, 1000.0).doc("between corners");
  bind("block_px", options_.block_px).unit("px").range(3, 51).doc("odd side of the stereo matching block");
  bind("min_disparity_px", options_.min_disparity_px).unit("px").range(0.01, 1000.0)
      .doc("farther points are not triangulated");
  bind("max_disparity_px", options_.max_disparity_px).unit("px").range(4, 4096).doc("searched along the row");
  bind("min_correlation", options_.min_correlation).range(0.01, 0.999).doc("normalized cross-correlation of a stereo match");
  bind("klt_window_px", options_.klt_window_px).unit("px").range(5, 101).doc("odd side of the tracking window");
  bind("klt_levels", options_.klt_levels).range(0, 8).doc("pyramid levels above the image");
  bind("max_forward_backward_px", options_.max_forward_backward_px).unit("px").range(0.01, 100.0)
      .doc("a track that does not come back to within this is dropped");
  bind("ransac_reprojection_px", options_.ransac_reprojection_px).unit("px").range(0.01, 100.0)
      .doc("RANSAC inlier threshold");
  bind("ransac_iterations", options_.ransac_iterations).range(10, 100000).doc("RANSAC iterations");
  bind("min_inliers", options_.min_inliers).range(6, 100000).doc("fewer: tracking lost");
  bind("keyframe_min_inliers", options_.keyframe_min_inliers).range(6, 100000)
      .doc("fewer inliers: the current pair becomes the keyframe");
  bind("keyframe_min_tracked", options_.keyframe_min_tracked).range(0.01, 1.0)
      .doc("fewer of the keyframe's features still tracked (fraction): new keyframe");
}

void StereoVoComponent::configure() {
  try {
    options_.validate();
  } catch (const InputError& e) {
    throw InputError(e.message(), std::nullopt, "fix the parameter");
  }
  StereoPairComponent::configure();
  // The VO's frame starts where the wheel odometry's does: at base_link when the run starts (the
  // VO's first pair). So both dead reckonings show side by side below odom.
  declare_frame(name() + "_odom", kOdomFrame, Isometry3::Identity());
}

void StereoVoComponent::start(TimeNs) {
  vo_.reset();
  T_odom_base_ = Isometry3::Identity();
  pose_covariance_.setZero();
  distance_m_ = 0.0;
  last_stamp_.reset();
  odometry_history_.clear();
  odometry_at_last_.reset();
}

std::optional<Isometry3> StereoVoComponent::odometry_motion(TimeNs stamp) {
  if (!odometry_in_.connected()) return std::nullopt;
  odometry_in_.consume([&](const Sample<Odometry>& s) { odometry_history_.push_back(s); });
  // The newest odometry sample at or before the pair's stamp.
  std::optional<Pose2> now;
  std::size_t newest = 0;
  for (std::size_t k = 0; k < odometry_history_.size(); ++k) {
    if (odometry_history_[k].stamp > stamp) break;
    now = odometry_history_[k].value().pose;
    newest = k;
  }
  if (now) odometry_history_.erase(odometry_history_.begin(), odometry_history_.begin() + static_cast<std::ptrdiff_t>(newest));
  std::optional<Isometry3> motion;
  if (now && odometry_at_last_) {
    const Pose2 d = odometry_at_last_->inverse() * *now;
    Isometry3 T = Isometry3::Identity();
    T.translation() = Vec3(d.x, d.y, 0.0);
    T.linear() = Eigen::AngleAxisd(d.theta, Vec3::UnitZ()).toRotationMatrix();
    motion = T;
  }
  odometry_at_last_ = now;
  return motion;
}

void StereoVoComponent::on_pair(const Sample<Image>& left, const StereoRectifier::Pair& pair, const StereoGeometry& g) {
  if (!vo_) {
    if (!(g.fb_px_m > 0.0)) {
      throw InputError(fmt::format("{}: the pair's baseline is unknown (images of one frame, no calibration)", name()),
                       std::nullopt, "give the calibration or baseline_m parameter");
    }
    vo_.emplace(options_, g);
  }
  cv::Mat l = pair.left, r = pair.right;
  if (l.type() == CV_8UC3) {
    cv::cvtColor(pair.left, l, cv::COLOR_RGB2GRAY);
    cv::cvtColor(pair.right, r, cv::COLOR_RGB2GRAY);
  }
  // The wheels' motion since the previous pair, as the camera's: T_optical_base M T_base_optical.
  const Isometry3 T_base_optical = frames().lookup(kBaseLinkFrame, optical_frame(left.frame.name()));
  std::optional<Isometry3> prior;
  if (const auto m = odometry_motion(left.stamp)) prior = T_base_optical.inverse() * *m * T_base_optical;
  with_prior_ += prior ? 1 : 0;
  const auto t0 = std::chrono::steady_clock::now();
  const StereoVoResult result = vo_->process(l, r, prior);
  vo_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  keyframes_ += result.keyframe ? 1 : 0;
  if (result.status == StereoVoResult::Status::kStarted) {
    ++started_;
    last_stamp_ = left.stamp;
    return;
  }
  if (result.status == StereoVoResult::Status::kLost) {
    ++lost_;
    last_stamp_.reset();
    return;
  }
  ++tracked_;
  inliers_sum_ += result.inliers;
  rms_sum_ += result.reprojection_rms_px;
  // The camera's motion as base_link's: T_base_prev_curr = T_base_optical T_prev_curr T_optical_base.
  const Isometry3 motion = T_base_optical * result.T_prev_curr * T_base_optical.inverse();
  const Mat6 A = adjoint(T_base_optical);
  const Mat6 motion_covariance = A * result.covariance * A.transpose();
  // Composed: T_odom_base <- T_odom_base motion; the covariance of a left perturbation in odom.
  const Mat6 B = adjoint(T_odom_base_);
  pose_covariance_ += B * motion_covariance * B.transpose();
  const double yaw_before = yaw_of(T_odom_base_);
  T_odom_base_ = T_odom_base_ * motion;
  const double step = std::hypot(motion.translation().x(), motion.translation().y());
  distance_m_ += motion.translation().norm();
  motion_.publish(make_sample(left.stamp, Frame(std::string(kBaseLinkFrame)), to_pose(motion, motion_covariance)));
  const Frame odom(name() + "_odom");
  pose_.publish(make_sample(left.stamp, odom, to_pose(T_odom_base_, pose_covariance_)));
  Odometry o;
  o.pose = Pose2{T_odom_base_.translation().x(), T_odom_base_.translation().y(), yaw_of(T_odom_base_)};
  o.distance_m = distance_m_;
  if (last_stamp_ && left.stamp > *last_stamp_) {
    const double dt = ns_to_seconds(left.stamp - *last_stamp_);
    o.linear_velocity_mps = (motion.translation().x() >= 0.0 ? step : -step) / dt;
    o.angular_velocity_radps = wrap_angle(o.pose.theta - yaw_before) / dt;
  }
  odometry_.publish(make_sample(left.stamp, odom, o));
  last_stamp_ = left.stamp;
}

nlohmann::json StereoVoComponent::report() const {
  const double n = static_cast<double>(tracked_);
  return {{"pairs", pairs()},
          {"unpaired_images", unpaired()},
          {"tracked", tracked_},
          {"lost", lost_},
          {"starts", started_},
          {"keyframes", keyframes_},
          {"pairs_with_odometry_prior", with_prior_},
          {"mean_inliers", tracked_ > 0 ? inliers_sum_ / n : 0.0},
          {"mean_reprojection_rms_px", tracked_ > 0 ? rms_sum_ / n : 0.0},
          {"distance_m", distance_m_},
          {"ms_per_pair", pairs() > 0 ? 1e3 * vo_s_ / static_cast<double>(pairs()) : 0.0}};
}

}  // namespace vtb::perception
