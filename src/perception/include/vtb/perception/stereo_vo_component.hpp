#pragma once
// perception.stereo_vo: stereo visual odometry (StereoVo) as a virtual sensor. Inputs `left` and
// `right` as perception.stereo_disparity takes them (paired by stamp, rectified from a
// calibration file or the frame tree; mono8, or rgb8 taken as its luminance). The camera's motion
// is turned into the motion of base_link through the camera's mount (frame tree: base_link ->
// the left image's optical frame). Outputs, per pair that is tracked:
//   motion    vtb.Pose3DWithCovariance, frame base_link: the base's motion since the previous
//             pair (its pose then, at the previous stamp, is the identity), with its covariance
//             (x y z, then rotation about x y z; m and rad)
//   pose      vtb.Pose3DWithCovariance, frame "<name>_odom": base_link's pose composed from the
//             motions since the start (the covariance summed as the motions are composed); the
//             component declares "<name>_odom" at "odom" (both dead reckonings start at base_link
//             when the run starts, if the first pair comes then)
//   odometry  vtb.Odometry, frame "<name>_odom": the same pose in the plane (x, y, yaw), the
//             forward speed and yaw rate over the last interval, the path length
// A pair whose tracking is lost gives no output (counted in the report as `lost`); the pose then
// holds where it was and the next tracked pair moves it on from there.
//
// Optional input `prior_odometry` (vtb.Odometry, e.g. the wheel odometry): its motion between two
// pairs' stamps is where the tracking of the second starts (as rovers' VO starts from the wheels'
// estimate); without it the last motion is assumed to go on, which fails when a turn starts
// between two frames far apart. The prior only places the search: the motion is the images'.

#include <optional>
#include <vector>

#include "vtb/board/types.hpp"
#include "vtb/perception/stereo_pair_input.hpp"
#include "vtb/perception/stereo_vo.hpp"

namespace vtb::perception {

class StereoVoComponent final : public StereoPairComponent {
 public:
  explicit StereoVoComponent(const ComponentContext& ctx);
  void configure() override;
  void start(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  void on_pair(const Sample<Image>& left, const StereoRectifier::Pair& pair, const StereoGeometry& geometry) override;

  /// The odometry's motion of base_link from the previous pair's stamp to `stamp` (nullopt
  /// without odometry samples at both).
  [[nodiscard]] std::optional<Isometry3> odometry_motion(TimeNs stamp);

  StereoVoOptions options_;
  Input<Odometry>& odometry_in_;
  Output<Pose3DWithCovariance>& motion_;
  Output<Pose3DWithCovariance>& pose_;
  Output<Odometry>& odometry_;
  std::optional<StereoVo> vo_;
  Isometry3 T_odom_base_ = Isometry3::Identity();
  Eigen::Matrix<double, 6, 6> pose_covariance_ = Eigen::Matrix<double, 6, 6>::Zero();
  double distance_m_ = 0.0;
  std::optional<TimeNs> last_stamp_;
  std::vector<Sample<Odometry>> odometry_history_;  ///< since shortly before the previous pair
  std::optional<Pose2> odometry_at_last_;           ///< the odometry's pose at the previous pair
  std::uint64_t with_prior_ = 0;
  std::uint64_t tracked_ = 0, lost_ = 0, keyframes_ = 0, started_ = 0;
  double inliers_sum_ = 0.0, rms_sum_ = 0.0, vo_s_ = 0.0;
};

}  // namespace vtb::perception
