#pragma once
// Stereo visual odometry on rectified pairs (the relative half of the two-mode localization
// unit): the camera's motion between frames, metric from the stereo baseline, with a covariance
// and a failure state. Keyframe-based, so that a still camera stays still:
//
//   1. A keyframe's features: Shi-Tomasi corners of its left image (at most max_features, at
//      least min_distance_px apart), each matched along its row in the right image (normalized
//      cross-correlation of a block, parabola-refined, with a uniqueness test), and triangulated
//      (z = f B / d).
//   2. Every new frame: the features tracked from the previous left image into the new one
//      (pyramidal Lucas-Kanade, from where a motion prior puts them: another sensor's, such as
//      the wheel odometry's, or else the last motion going on; a forward-backward check drops
//      unreliable tracks), the new camera pose against the keyframe's 3D points by
//      PnP with RANSAC (OpenCV, AP3P on minimal sets), then refined by Gauss-Newton on the
//      inliers' reprojection error;
//      the covariance is sigma^2 (J^T J)^-1 with sigma^2 from the residuals.
//   3. A new keyframe when too few features are still tracked or inliers remain; the pose of the
//      current frame is the new keyframe's.
//   4. Too few inliers: lost. The result says so (no motion is made up), and the next frame
//      starts from a new keyframe.
//
// Frames: the camera's optical frame (x right, y down, z forward). T_prev_curr maps the current
// frame's points into the previous one (the motion of the camera, as a pose of the current
// camera in the previous camera's frame).

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "vtb/core/geometry.hpp"
#include "vtb/perception/stereo_geometry.hpp"

namespace vtb::perception {

struct StereoVoOptions {
  int max_features = 500;            ///< corners per keyframe
  double quality_level = 0.005;      ///< Shi-Tomasi: corner strength relative to the strongest
  double min_distance_px = 12.0;     ///< between corners
  int block_px = 11;                 ///< odd side of the stereo matching block
  double min_disparity_px = 1.0;     ///< farther points are not triangulated (z <= f B / this)
  int max_disparity_px = 160;        ///< searched along the row
  double min_correlation = 0.8;      ///< NCC of a stereo match
  int klt_window_px = 21;            ///< odd side of the tracking window
  int klt_levels = 3;                ///< pyramid levels above the image
  double max_forward_backward_px = 0.5;  ///< a track that does not come back to within this is dropped
  double ransac_reprojection_px = 1.0;   ///< RANSAC inlier threshold
  int ransac_iterations = 200;
  int min_inliers = 25;              ///< fewer: tracking lost
  int keyframe_min_inliers = 120;    ///< fewer inliers: the current frame becomes a keyframe
  double keyframe_min_tracked = 0.6; ///< fewer of the keyframe's features still tracked: new keyframe

  /// Throws InputError naming the field.
  void validate() const;
};

struct StereoVoResult {
  enum class Status {
    kStarted,   ///< the first frame (or the first after lost tracking): a keyframe, no motion yet
    kTracking,  ///< a motion estimate
    kLost,      ///< too few inliers (or features): no motion estimate
  };
  Status status = Status::kStarted;
  Isometry3 T_prev_curr = Isometry3::Identity();  ///< motion since the previous frame (when tracking)
  /// Covariance of T_prev_curr: (x, y, z, rx, ry, rz), the translation in m and a rotation vector
  /// in rad, both in the previous camera's frame (when tracking).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity();
  bool keyframe = false;        ///< this frame is now the keyframe
  int features = 0;             ///< 3D points of the keyframe
  int tracked = 0;              ///< of them tracked into this frame
  int inliers = 0;              ///< of those consistent with the pose
  double reprojection_rms_px = 0.0;
};

/// One instance per camera stream (it keeps the keyframe and the previous image).
class StereoVo {
 public:
  /// Throws InputError for invalid options or geometry.
  StereoVo(StereoVoOptions options, StereoGeometry geometry);

  /// The next rectified pair (CV_8UC1, both of one size). `prior`: the camera's motion since the
  /// previous pair as another sensor has it (wheel odometry, IMU; optical frame), where tracking
  /// starts from; without one, the last motion is assumed to go on. Throws InputError for images
  /// of another type or size than the first ones.
  StereoVoResult process(const cv::Mat& left, const cv::Mat& right,
                         const std::optional<Isometry3>& prior = std::nullopt);

  /// Drops the keyframe and the previous image: the next frame starts afresh.
  void reset();

  [[nodiscard]] const StereoVoOptions& options() const { return options_; }

 private:
  void make_keyframe(const cv::Mat& left, const cv::Mat& right);

  StereoVoOptions options_;
  StereoGeometry rig_;
  cv::Size size_;
  std::vector<cv::Mat> previous_pyramid_;   ///< of the previous left image
  std::vector<cv::Point3d> key_points_;     ///< keyframe features, keyframe camera frame
  std::vector<cv::Point2f> tracked_;        ///< their positions in the previous frame
  std::vector<int> alive_;                  ///< indices into key_points_ still tracked
  Isometry3 T_key_prev_ = Isometry3::Identity();
  Isometry3 last_motion_ = Isometry3::Identity();  ///< T_prev_curr of the last tracked frame
  Eigen::Matrix<double, 6, 6> cov_key_prev_ = Eigen::Matrix<double, 6, 6>::Zero();
  bool has_keyframe_ = false;
};

/// Match of a left-image point along its row in the right image (normalized cross-correlation of
/// a block_px block; disparities min..max; parabola refinement). Returns the disparity, or a
/// negative number when the best match is weaker than min_correlation, not unique (a second
/// peak more than 2 px away within 0.05 of it) or at the search's end.
[[nodiscard]] double match_along_row(const cv::Mat& left, const cv::Mat& right, cv::Point2f p, int block_px,
                                     double min_disparity_px, int max_disparity_px, double min_correlation);

}  // namespace vtb::perception
