#include "vtb/perception/stereo_vo.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "vtb/core/error.hpp"

namespace vtb::perception {

namespace {

/// The rotation of rotation vector w.
Mat3 exp_so3(const Vec3& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Mat3::Identity() + skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw InputError(fmt::format("stereo VO: {} {}", field, what));
}

}  // namespace

void StereoVoOptions::validate() const {
  require(max_features >= 10, "max_features", "must be at least 10");
  require(quality_level > 0.0 && quality_level < 1.0, "quality_level", "must lie in (0, 1)");
  require(min_distance_px >= 1.0, "min_distance_px", "must be at least 1");
  require(block_px >= 3 && block_px % 2 == 1, "block_px", "must be odd and at least 3");
  require(min_disparity_px > 0.0, "min_disparity_px", "must be positive");
  require(max_disparity_px > min_disparity_px + 2.0, "max_disparity_px", "must exceed min_disparity_px by more than 2");
  require(min_correlation > 0.0 && min_correlation < 1.0, "min_correlation", "must lie in (0, 1)");
  require(klt_window_px >= 5 && klt_window_px % 2 == 1, "klt_window_px", "must be odd and at least 5");
  require(klt_levels >= 0 && klt_levels <= 8, "klt_levels", "must lie in 0..8");
  require(max_forward_backward_px > 0.0, "max_forward_backward_px", "must be positive");
  require(ransac_reprojection_px > 0.0, "ransac_reprojection_px", "must be positive");
  require(ransac_iterations >= 10, "ransac_iterations", "must be at least 10");
  require(min_inliers >= 6, "min_inliers", "must be at least 6 (a pose has 6 degrees of freedom)");
  require(keyframe_min_inliers >= min_inliers, "keyframe_min_inliers", "must be at least min_inliers");
  require(keyframe_min_tracked > 0.0 && keyframe_min_tracked <= 1.0, "keyframe_min_tracked", "must lie in (0, 1]");
}

double match_along_row(const cv::Mat& left, const cv::Mat& right, cv::Point2f p, int block_px, double min_disparity_px,
                       int max_disparity_px, double min_correlation) {
  const int half = block_px / 2;
  const int x = static_cast<int>(std::lround(p.x));
  const int y = static_cast<int>(std::lround(p.y));
  if (x - half < 0 || x + half >= left.cols || y - half < 0 || y + half >= left.rows) return -1.0;
  const int d_min = static_cast<int>(std::ceil(min_disparity_px));
  const int xr_lo = std::max(half, x - max_disparity_px);
  const int xr_hi = x - d_min;
  if (xr_hi - xr_lo < 2) return -1.0;
  const cv::Mat block = left(cv::Rect(x - half, y - half, block_px, block_px));
  const cv::Mat strip = right(cv::Rect(xr_lo - half, y - half, xr_hi - xr_lo + block_px, block_px));
  cv::Mat score;
  cv::matchTemplate(strip, block, score, cv::TM_CCOEFF_NORMED);
  const auto* s = score.ptr<float>(0);
  const int n = score.cols;
  int best = 0;
  for (int k = 1; k < n; ++k) {
    if (s[k] > s[best]) best = k;
  }
  if (!(s[best] >= min_correlation)) return -1.0;
  if (best == 0 || best == n - 1) return -1.0;  // at the search's end: the true match may lie beyond
  for (int k = 1; k + 1 < n; ++k) {
    if (std::abs(k - best) > 2 && s[k] >= s[k - 1] && s[k] >= s[k + 1] && s[k] > s[best] - 0.05F) return -1.0;
  }
  const double a = s[best - 1], b = s[best], c = s[best + 1];
  const double denominator = a - 2.0 * b + c;
  const double delta = denominator < 0.0 ? 0.5 * (a - c) / denominator : 0.0;
  const double xr = xr_lo + best + std::clamp(delta, -0.5, 0.5);
  return static_cast<double>(x) - xr;
}

StereoVo::StereoVo(StereoVoOptions options, StereoGeometry geometry) : options_(options), rig_(geometry) {
  options_.validate();
  rig_.validate();
}

void StereoVo::reset() {
  has_keyframe_ = false;
  previous_pyramid_.clear();
  key_points_.clear();
  tracked_.clear();
  alive_.clear();
  T_key_prev_ = Isometry3::Identity();
  last_motion_ = Isometry3::Identity();
  cov_key_prev_.setZero();
}

void StereoVo::make_keyframe(const cv::Mat& left, const cv::Mat& right) {
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(left, corners, options_.max_features, options_.quality_level, options_.min_distance_px);
  key_points_.clear();
  tracked_.clear();
  alive_.clear();
  for (const cv::Point2f& c : corners) {
    const double d = match_along_row(left, right, c, options_.block_px, options_.min_disparity_px,
                                     options_.max_disparity_px, options_.min_correlation);
    if (d < options_.min_disparity_px) continue;
    const double z = rig_.fb_px_m / d;
    alive_.push_back(static_cast<int>(key_points_.size()));
    key_points_.emplace_back((c.x - rig_.cx_px) * z / rig_.fx_px, (c.y - rig_.cy_px) * z / rig_.fx_px, z);
    tracked_.push_back(c);
  }
  has_keyframe_ = static_cast<int>(key_points_.size()) >= options_.min_inliers;
  T_key_prev_ = Isometry3::Identity();
  cov_key_prev_.setZero();
}

StereoVoResult StereoVo::process(const cv::Mat& left, const cv::Mat& right, const std::optional<Isometry3>& prior) {
  if (left.type() != CV_8UC1 || right.type() != CV_8UC1 || left.size() != right.size() || left.empty()) {
    throw InputError(fmt::format("stereo VO: needs two 8-bit grey images of one size (got {}x{} type {} and {}x{} "
                                 "type {})",
                                 left.cols, left.rows, left.type(), right.cols, right.rows, right.type()));
  }
  if (size_.area() == 0) size_ = left.size();
  if (left.size() != size_) {
    throw InputError(fmt::format("stereo VO: a {}x{} pair after {}x{} ones", left.cols, left.rows, size_.width,
                                 size_.height));
  }
  const cv::Size window(options_.klt_window_px, options_.klt_window_px);
  std::vector<cv::Mat> pyramid;
  cv::buildOpticalFlowPyramid(left, pyramid, window, options_.klt_levels);
  StereoVoResult result;

  auto restart = [&](StereoVoResult::Status status) {
    make_keyframe(left, right);
    previous_pyramid_ = std::move(pyramid);
    last_motion_ = Isometry3::Identity();
    result.status = has_keyframe_ ? status : StereoVoResult::Status::kLost;
    result.keyframe = has_keyframe_;
    result.features = static_cast<int>(key_points_.size());
    return result;
  };
  if (!has_keyframe_ || previous_pyramid_.empty()) return restart(StereoVoResult::Status::kStarted);
  result.features = static_cast<int>(key_points_.size());

  // Track from the previous frame, starting where the prior (or the motion so far) puts each point.
  const Isometry3 T_key_pred = T_key_prev_ * (prior ? *prior : last_motion_);
  const Isometry3 T_pred_key = T_key_pred.inverse();
  std::vector<cv::Point2f> next(tracked_.size());
  for (std::size_t k = 0; k < tracked_.size(); ++k) {
    const cv::Point3d& X = key_points_[static_cast<std::size_t>(alive_[k])];
    const Vec3 p = T_pred_key * Vec3(X.x, X.y, X.z);
    next[k] = p.z() > 0.0 ? cv::Point2f(static_cast<float>(rig_.fx_px * p.x() / p.z() + rig_.cx_px),
                                        static_cast<float>(rig_.fx_px * p.y() / p.z() + rig_.cy_px))
                          : tracked_[k];
  }
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<std::uint8_t> ok, back_ok;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(previous_pyramid_, pyramid, tracked_, next, ok, err, window, options_.klt_levels, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  std::vector<cv::Point2f> back = tracked_;
  cv::calcOpticalFlowPyrLK(pyramid, previous_pyramid_, next, back, back_ok, err, window, options_.klt_levels, criteria,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  std::vector<int> kept;  // indices into tracked_
  for (std::size_t k = 0; k < tracked_.size(); ++k) {
    const cv::Point2f q = next[k];
    if (ok[k] == 0 || back_ok[k] == 0 || q.x < 0.0F || q.y < 0.0F || q.x > static_cast<float>(size_.width - 1) ||
        q.y > static_cast<float>(size_.height - 1)) {
      continue;
    }
    const cv::Point2f e = back[k] - tracked_[k];
    if (std::hypot(e.x, e.y) <= options_.max_forward_backward_px) kept.push_back(static_cast<int>(k));
  }
  result.tracked = static_cast<int>(kept.size());
  if (result.tracked < options_.min_inliers) {
    restart(StereoVoResult::Status::kLost);
    result.status = StereoVoResult::Status::kLost;
    result.tracked = static_cast<int>(kept.size());
    return result;
  }

  // Pose against the keyframe's points: RANSAC PnP from the prediction, then Gauss-Newton.
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const int k : kept) {
    object.push_back(key_points_[static_cast<std::size_t>(alive_[static_cast<std::size_t>(k)])]);
    image.emplace_back(next[static_cast<std::size_t>(k)].x, next[static_cast<std::size_t>(k)].y);
  }
  const cv::Matx33d K(rig_.fx_px, 0.0, rig_.cx_px, 0.0, rig_.fx_px, rig_.cy_px, 0.0, 0.0, 1.0);
  cv::Mat R_pred;
  cv::eigen2cv(Eigen::Matrix3d(T_pred_key.linear()), R_pred);
  cv::Mat rvec, tvec;
  cv::Rodrigues(R_pred, rvec);
  tvec = (cv::Mat_<double>(3, 1) << T_pred_key.translation().x(), T_pred_key.translation().y(),
          T_pred_key.translation().z());
  std::vector<int> inliers;
  const bool found = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, options_.ransac_iterations,
                                        static_cast<float>(options_.ransac_reprojection_px), 0.999, inliers,
                                        cv::SOLVEPNP_AP3P);
  if (!found || static_cast<int>(inliers.size()) < options_.min_inliers) {
    restart(StereoVoResult::Status::kLost);
    result.status = StereoVoResult::Status::kLost;
    result.tracked = static_cast<int>(kept.size());
    result.inliers = static_cast<int>(inliers.size());
    return result;
  }
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Mat3 R;
  cv::cv2eigen(R_cv, R);
  Vec3 t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));

  // Gauss-Newton on the inliers' reprojection error, T_curr_key <- Exp(delta) T_curr_key; the
  // inliers are taken again after each step (residual within the RANSAC threshold).
  Mat6 H = Mat6::Zero();
  double rss = 0.0;
  std::vector<int> use = inliers;
  for (int iteration = 0; iteration < 6; ++iteration) {
    H.setZero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    rss = 0.0;
    for (const int k : use) {
      const cv::Point3d& X = object[static_cast<std::size_t>(k)];
      const Vec3 p = R * Vec3(X.x, X.y, X.z) + t;
      if (p.z() <= 1e-6) continue;
      const double iz = 1.0 / p.z();
      const Eigen::Vector2d r(rig_.fx_px * p.x() * iz + rig_.cx_px - image[static_cast<std::size_t>(k)].x,
                              rig_.fx_px * p.y() * iz + rig_.cy_px - image[static_cast<std::size_t>(k)].y);
      Eigen::Matrix<double, 2, 3> dproj;
      dproj << rig_.fx_px * iz, 0.0, -rig_.fx_px * p.x() * iz * iz, 0.0, rig_.fx_px * iz, -rig_.fx_px * p.y() * iz * iz;
      Eigen::Matrix<double, 3, 6> dp;
      dp.leftCols<3>() = Mat3::Identity();
      dp.rightCols<3>() = -skew(p);
      const Eigen::Matrix<double, 2, 6> J = dproj * dp;
      H += J.transpose() * J;
      g += J.transpose() * r;
      rss += r.squaredNorm();
    }
    const Eigen::Matrix<double, 6, 1> delta = -H.ldlt().solve(g);
    if (!delta.allFinite()) break;
    const Mat3 dR = exp_so3(delta.tail<3>());
    R = dR * R;
    t = dR * t + delta.head<3>();
    // Inliers again at the new pose.
    std::vector<int> again;
    for (std::size_t k = 0; k < object.size(); ++k) {
      const Vec3 p = R * Vec3(object[k].x, object[k].y, object[k].z) + t;
      if (p.z() <= 1e-6) continue;
      const double ex = rig_.fx_px * p.x() / p.z() + rig_.cx_px - image[k].x;
      const double ey = rig_.fx_px * p.y() / p.z() + rig_.cy_px - image[k].y;
      if (std::hypot(ex, ey) <= options_.ransac_reprojection_px) again.push_back(static_cast<int>(k));
    }
    use = std::move(again);
    if (delta.norm() < 1e-10 || static_cast<int>(use.size()) < options_.min_inliers) break;
  }
  result.inliers = static_cast<int>(use.size());
  if (result.inliers < options_.min_inliers || !R.allFinite() || !t.allFinite()) {
    restart(StereoVoResult::Status::kLost);
    result.status = StereoVoResult::Status::kLost;
    result.tracked = static_cast<int>(kept.size());
    return result;
  }
  const int dof = 2 * static_cast<int>(use.size()) - 6;
  const double sigma2 = std::max(rss / std::max(dof, 1), 1e-4);
  result.reprojection_rms_px = std::sqrt(rss / std::max<double>(1.0, static_cast<double>(use.size())));

  Isometry3 T_curr_key = Isometry3::Identity();
  T_curr_key.linear() = R;
  T_curr_key.translation() = t;
  const Isometry3 T_key_curr = T_curr_key.inverse();
  result.T_prev_curr = T_key_prev_.inverse() * T_key_curr;
  // The pose's covariance as a perturbation of T_key_curr on its right (current frame); the
  // increment's in the previous frame adds the previous pose's (both against one keyframe, so
  // this is on the safe side).
  const Mat6 cov_curr = sigma2 * H.inverse();
  const Mat6 A = adjoint(result.T_prev_curr);
  result.covariance = A * cov_curr * A.transpose() + cov_key_prev_;
  result.status = StereoVoResult::Status::kTracking;

  // Keep the inliers; a new keyframe when too few remain.
  std::vector<cv::Point2f> still;
  std::vector<int> still_alive;
  for (const int k : use) {
    const auto tk = static_cast<std::size_t>(kept[static_cast<std::size_t>(k)]);
    still.push_back(next[tk]);
    still_alive.push_back(alive_[tk]);
  }
  last_motion_ = result.T_prev_curr;
  previous_pyramid_ = std::move(pyramid);
  if (result.inliers < options_.keyframe_min_inliers ||
      static_cast<double>(result.inliers) < options_.keyframe_min_tracked * static_cast<double>(key_points_.size())) {
    make_keyframe(left, right);
    result.keyframe = true;
    if (!has_keyframe_) {
      // No usable points in this frame for the next: the next frame starts afresh.
      previous_pyramid_.clear();
    }
  } else {
    tracked_ = std::move(still);
    alive_ = std::move(still_alive);
    T_key_prev_ = T_key_curr;
    cov_key_prev_ = cov_curr;
  }
  return result;
}

}  // namespace vtb::perception
