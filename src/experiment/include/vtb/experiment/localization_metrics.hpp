#pragma once
// experiment.localization_metrics: scores a localizer's pose stream against the ground truth.
//
// Inputs: `estimate` (vtb.GpsFix, trigger; the Visual GPS output in frame "map": status kEstimate
// while tracking, kNoFix while uninitialized or searching, the particle mean either way) and
// `truth` (vtb.Pose3DWithCovariance, trigger; the rover's truth pose, or the replayed Vicon truth
// of a recording). Both are scored as they come by a LocalizationAccumulator (metrics.hpp), which
// keeps only what later samples can still need, so memory stays flat over a mission-length run;
// the truth may come at another rate than the estimates, and after them (late, in bursts). Each
// stream must come in time order: a sample earlier than the last of its input is rejected and
// counted (out_of_order_estimates / out_of_order_truth, also in rejected_estimates /
// rejected_truth). `odometry` (vtb.Odometry, optional) is counted (for a later dead-reckoning
// comparison).
//
// report() = {"metrics": {...}} with the names of metrics.hpp (prefixed by the `prefix` param):
// ate_rmse_m, median_error_m, max_error_m, final_error_m, heading_rmse_rad, convergence_time_s,
// converged_fraction, rpe_10m_rmse_m, nees_mean, mode_fraction_tracking, mode_fraction_search,
// time_to_correct_fix_s, wrong_converged_s, longest_wrong_converged_s (correct_fix_m and
// wrong_pose_m set their distances), estimate_samples. A metric that cannot be computed is null, and `<prefix>metrics_reason` says
// why; never NaN. A status other than kNoFix counts as tracking / converged (a real GPS fed in as
// the estimate is "converged" whenever it has a fix).

#include <mutex>
#include <optional>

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

  /// The metrics over everything received so far, as if the run ended now (final after stop());
  /// `trace` is empty (the rows go to on_trace_row).
  [[nodiscard]] LocalizationMetrics metrics() const;
  /// Called with each matched estimate's row (metrics.hpp, TraceRow) as it is matched, in time
  /// order; the component keeps none. Set before the run.
  void on_trace_row(LocalizationAccumulator::RowSink sink);
  /// Samples accepted so far.
  [[nodiscard]] std::size_t estimate_count() const;
  [[nodiscard]] std::size_t truth_count() const;
  [[nodiscard]] std::size_t odometry_count() const { return odometry_samples_; }
  /// Truth samples held now (the accumulator's interpolation window).
  [[nodiscard]] std::size_t retained_truth() const;

 private:
  void drain();
  [[nodiscard]] MetricsOptions options() const;

  Input<GpsFix>& estimate_ = input<GpsFix>("estimate", InputKind::kTrigger,
                                           "the localizer's pose (Visual GPS output, frame map)", 256);
  Input<Pose3DWithCovariance>& truth_ = input<Pose3DWithCovariance>(
      "truth", InputKind::kTrigger, "ground-truth pose (rover.truth, or replayed truth in frame map)", 256);
  Input<Odometry>& odometry_ =
      input<Odometry>("odometry", InputKind::kTrigger, "wheel / visual odometry (optional; only counted)", 256);
  Param<std::string>& prefix_ = param("prefix", "").doc("prefix of the metric names in summary.json (e.g. vgps_)");
  Param<double>& rpe_delta_ = param<double>("rpe_delta_m", 10.0)
                                  .unit("m")
                                  .range(0.1, 1e6)
                                  .doc("travelled truth distance of a relative pose error pair");
  Param<double>& rpe_tolerance_ = param<double>("rpe_tolerance", 0.1)
                                      .range(0.0, 10.0)
                                      .doc("an RPE pair may span up to (1 + this) * rpe_delta_m of travel");
  Param<double>& correct_fix_m_ = param<double>("correct_fix_m", 1.0)
                                      .unit("m")
                                      .range(1e-3, 1e6)
                                      .doc("a converged estimate this close to the truth is a correct fix "
                                           "(time_to_correct_fix_s)");
  Param<double>& wrong_pose_m_ = param<double>("wrong_pose_m", 5.0)
                                     .unit("m")
                                     .range(1e-3, 1e6)
                                     .doc("a converged estimate further from the truth is on a wrong pose "
                                          "(wrong_converged_s), >= correct_fix_m");

  mutable std::mutex mutex_;  // report() may come from another thread
  std::optional<LocalizationAccumulator> accumulator_;  // made in configure()
  std::optional<LocalizationMetrics> final_;            // after stop()
  LocalizationAccumulator::RowSink row_sink_;
  bool inputs_checked_ = false;
  std::size_t odometry_samples_ = 0;
  std::size_t rejected_estimates_ = 0;  // non-finite positions or out of time order
  std::size_t rejected_truth_ = 0;
  std::size_t out_of_order_estimates_ = 0, out_of_order_truth_ = 0;
  std::string estimate_frame_, truth_frame_;
};

}  // namespace vtb::experiment
