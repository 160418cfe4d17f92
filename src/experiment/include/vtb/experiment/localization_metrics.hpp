#pragma once
// experiment.localization_metrics: scores a localizer's pose stream against the ground truth.
//
// Inputs: `estimate` (vtb.GpsFix, trigger; the Visual GPS output in frame "map": status kEstimate
// while tracking, kNoFix while uninitialized or searching, the particle mean either way) and
// `truth` (vtb.Pose3DWithCovariance, trigger; the rover's truth pose, or the replayed Vicon truth
// of a recording). Both are buffered for the whole run and scored when it ends, so the truth may
// come at another rate than the estimates, and after them. `odometry` (vtb.Odometry, optional) is
// buffered for later use (dead-reckoning comparison).
//
// report() = {"metrics": {...}} with the names of metrics.hpp (prefixed by the `prefix` param):
// ate_rmse_m, median_error_m, max_error_m, final_error_m, heading_rmse_rad, convergence_time_s,
// converged_fraction, rpe_10m_rmse_m, nees_mean, mode_fraction_tracking, mode_fraction_search,
// estimate_samples. A metric that cannot be computed is null, and `<prefix>metrics_reason` says
// why; never NaN. A status other than kNoFix counts as tracking / converged (a real GPS fed in as
// the estimate is "converged" whenever it has a fix).

#include <mutex>
#include <optional>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/board/types.hpp"
#include "vtb/experiment/metrics.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::experiment {

class LocalizationMetricsComponent final : public Component {
 public:
  explicit LocalizationMetricsComponent(const ComponentContext& ctx);

  void configure() override;
  void react(TimeNs now) override;
  void stop() override;
  [[nodiscard]] nlohmann::json report() const override;

  /// The metrics over everything received so far (computed once after stop(), else on demand).
  [[nodiscard]] const LocalizationMetrics& metrics() const;
  /// The matched time series (for metrics.csv and the run report).
  [[nodiscard]] const std::vector<TraceRow>& trace() const { return metrics().trace; }
  /// Samples kept so far.
  [[nodiscard]] std::size_t estimate_count() const { return estimates_.size(); }
  [[nodiscard]] std::size_t truth_count() const { return truth_samples_.size(); }
  [[nodiscard]] std::size_t odometry_count() const { return odometry_samples_.size(); }

 private:
  void drain();

  Input<GpsFix>& estimate_ = input<GpsFix>("estimate", InputKind::kTrigger,
                                           "the localizer's pose (Visual GPS output, frame map)", 256);
  Input<Pose3DWithCovariance>& truth_ = input<Pose3DWithCovariance>(
      "truth", InputKind::kTrigger, "ground-truth pose (rover.truth, or replayed truth in frame map)", 256);
  Input<Odometry>& odometry_ =
      input<Odometry>("odometry", InputKind::kTrigger, "wheel / visual odometry (optional; kept for later use)", 256);
  Param<std::string>& prefix_ = param("prefix", "").doc("prefix of the metric names in summary.json (e.g. vgps_)");
  Param<double>& rpe_delta_ = param<double>("rpe_delta_m", 10.0)
                                  .unit("m")
                                  .range(0.1, 1e6)
                                  .doc("travelled truth distance of a relative pose error pair");
  Param<double>& rpe_tolerance_ = param<double>("rpe_tolerance", 0.1)
                                      .range(0.0, 10.0)
                                      .doc("an RPE pair may span up to (1 + this) * rpe_delta_m of travel");

  std::vector<EstimatePose2> estimates_;
  std::vector<TruthPose2> truth_samples_;
  std::vector<Sample<Odometry>> odometry_samples_;
  std::size_t rejected_estimates_ = 0;  // non-finite positions
  std::size_t rejected_truth_ = 0;
  std::string estimate_frame_, truth_frame_;
  mutable std::mutex cache_mutex_;
  mutable std::optional<LocalizationMetrics> cache_;
};

}  // namespace vtb::experiment
