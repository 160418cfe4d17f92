#pragma once
// experiment.odometry_drift: scores a relative pose stream (a visual or wheel odometry's composed
// pose, in its own frame) against the ground truth the way the KITTI odometry benchmark does.
//
// Inputs: `estimate` (vtb.Pose3DWithCovariance, trigger: e.g. perception.stereo_vo's `pose`) and
// `truth` (vtb.Pose3DWithCovariance, trigger: rover.truth, the base's true pose). Each estimate is
// paired with the truth at its stamp (the latest truth sample at or before it, within
// max_truth_gap_s; estimates without one are counted and left out). Only relative poses count,
// so the estimate's frame may start anywhere.
//
// At the end (report() = {"metrics": {...}}, names prefixed by `prefix`, default "vo_"):
//   translation_drift_pct      mean over all segments of |translation error| / distance [%]
//   rotation_drift_deg_per_m   mean over all segments of rotation error / distance [deg/m]
//   segments                   the segments: every paired sample as a start and every length of
//                              segment_lengths_m (along the true path) that the run still holds,
//                              ending at the first sample at least that far along; the distance
//                              is the true path between the segment's two samples
//   rpe_translation_rmse_m     per-frame relative pose error (consecutive paired samples):
//   rpe_rotation_rmse_deg      RMS of the translation and the rotation error
//   distance_m                 the true path length over the paired samples
//   frames                     paired samples
// A metric without data is null, and `<prefix>metrics_reason` says why.

#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb::experiment {

/// The figures above from paired poses (estimate and truth at the same instants, in order).
struct OdometryDrift {
  double translation_pct = 0.0;
  double rotation_deg_per_m = 0.0;
  std::size_t segments = 0;
  double rpe_translation_rmse_m = 0.0;
  double rpe_rotation_rmse_deg = 0.0;
  double distance_m = 0.0;
};
[[nodiscard]] OdometryDrift odometry_drift(const std::vector<Isometry3>& estimate, const std::vector<Isometry3>& truth,
                                           const std::vector<double>& segment_lengths_m);

class OdometryDriftComponent final : public Component {
 public:
  explicit OdometryDriftComponent(const ComponentContext& ctx);
  void configure() override;
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;

 private:
  Input<Pose3DWithCovariance>& estimate_ = input<Pose3DWithCovariance>(
      "estimate", InputKind::kTrigger, "the odometry's composed pose (e.g. perception.stereo_vo's pose)", 256);
  Input<Pose3DWithCovariance>& truth_ =
      input<Pose3DWithCovariance>("truth", InputKind::kTrigger, "the base's true pose (rover.truth)", 4096);
  Param<std::string>& prefix_ = param("prefix", "vo_").doc("prefix of the metric names in summary.json");
  Param<std::vector<double>>& lengths_ = param<std::vector<double>>(
      "segment_lengths_m", {10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0})
      .doc("segment lengths along the true path (KITTI uses 100 to 800 m on its long sequences)");
  Param<double>& max_gap_ = param<double>("max_truth_gap_s", 0.05).unit("s").range(0.0, 10.0)
                                .doc("an estimate pairs with the latest truth sample at most this much older");
  std::vector<Isometry3> estimates_, truths_;
  std::vector<std::pair<TimeNs, Isometry3>> pending_truth_;  ///< newest last
  std::vector<std::pair<TimeNs, Isometry3>> pending_estimates_;
  std::uint64_t unpaired_ = 0;
};

}  // namespace vtb::experiment
