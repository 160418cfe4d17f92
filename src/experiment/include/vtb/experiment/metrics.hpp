#pragma once
// Localization metrics on time-stamped 2D trajectories: pure functions, no board, no files.
//
// A *truth* trajectory (x, y, heading at its own times, e.g. the rover's truth pose or Vicon) is
// interpolated to the *estimate* times (linear in x and y, along the shorter arc in heading; no
// extrapolation: estimates outside the truth's time range are not scored). Definitions:
//
//   position error e_i   = |p_est(t_i) - p_truth(t_i)| (horizontal, metres)
//   ATE RMSE             = sqrt(mean e_i^2) over the scored samples; median, max and final (the
//                          last scored sample) of the same e_i
//   heading error        = wrap(heading_est - heading_truth) to (-pi, pi]; RMSE over the scored
//                          samples that carry a heading
//   RPE per D metres     = for each scored sample i, the first later scored sample j whose truth
//                          path length s(t_j) - s(t_i) >= D (s = arc length along the full truth
//                          polyline, interpolated); pairs with s_j - s_i > (1 + rpe_tolerance) D
//                          (a gap in the estimates) are skipped. The relative translation of each
//                          trajectory is taken in its own frame at i, d = R(heading_i)^T (p_j - p_i),
//                          and the pair's error is |d_est - d_truth| (the translation of
//                          (T_i^-1 T_j)_truth^-1 (T_i^-1 T_j)_est). Without headings the world-frame
//                          displacements are compared. RPE RMSE = sqrt(mean error^2) over the pairs.
//   NEES                 = e^T P^-1 e for the 2D position error e and the reported 2x2 position
//                          covariance P; its mean is ~2 for an honest filter (chi-square, 2 dof).
//                          Samples whose P is not positive definite are skipped (counted).
//   time fractions       = each estimate sample holds until the next one; fractions of the time
//                          from the first to the last estimate (by count if they share one time)
//   convergence time     = t(first converged sample) - t(first estimate sample)
//   fix times            = on the matched samples, each holding until the next matched one:
//                          time converged on a wrong pose = the time the estimate was converged
//                          and more than wrong_pose_m from the truth (in total, and the longest
//                          stretch); time to a correct fix = t(first converged matched sample
//                          within correct_fix_m of the truth) - t(first estimate sample). A
//                          localizer may be unsure for as long as it must; it must not be sure of
//                          a wrong place.
//
// The *scored* samples are the estimates from the first converged one on (all statuses: after
// the first convergence, a lost filter's errors count), within the truth's time range.
//
// One algorithm, online: LocalizationAccumulator takes the two streams as they come and keeps
// only what later samples can still need (see there); compute_localization_metrics sorts its
// arguments and feeds them to one.

#include <cstddef>
#include <deque>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vtb/core/geometry.hpp"  // wrap_angle

namespace vtb::experiment {

/// A ground-truth pose at a time.
struct TruthPose2 {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;  ///< yaw counter-clockwise from +x
};

/// What a localizer reported at a time.
struct EstimatePose2 {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  bool has_heading = false;
  double heading_rad = 0.0;
  /// 2x2 position covariance, row-major over x, y [m^2]; all zero = not reported.
  double cov_xx = 0.0, cov_xy = 0.0, cov_yy = 0.0;
  /// Tracking / converged (a Visual GPS kEstimate); false while uninitialized or searching.
  bool converged = false;
};

/// The truth at `t_s` (sorted by time, ties allowed), or nullopt outside [first, last] time.
[[nodiscard]] std::optional<TruthPose2> interpolate(std::span<const TruthPose2> truth, double t_s);

/// Cumulative horizontal path length of the truth at its own samples (s[0] = 0).
[[nodiscard]] std::vector<double> path_length(std::span<const TruthPose2> truth);

/// sqrt(mean(v^2)); nullopt for an empty span.
[[nodiscard]] std::optional<double> rms(std::span<const double> values);
/// The median (mean of the two middle values for an even count); nullopt for an empty span.
[[nodiscard]] std::optional<double> median(std::span<const double> values);
/// e^T P^-1 e for P = [[xx, xy], [xy, yy]]; nullopt unless P is positive definite.
[[nodiscard]] std::optional<double> nees_2d(double ex, double ey, double cov_xx, double cov_xy, double cov_yy);

/// Relative pose error pairs (see the header); `truth_at`/`estimate` are matched sample by sample
/// (truth interpolated to the estimate times), `s_m` the truth path length at those times.
/// Returns the per-pair errors [m].
[[nodiscard]] std::vector<double> relative_pose_errors(std::span<const TruthPose2> truth_at,
                                                       std::span<const EstimatePose2> estimate,
                                                       std::span<const double> s_m, double delta_m,
                                                       double tolerance);

struct MetricsOptions {
  double rpe_delta_m = 10.0;   // travelled truth distance of an RPE pair [m]
  double rpe_tolerance = 0.1;  // pairs may span up to (1 + this) * rpe_delta_m of travel
  double correct_fix_m = 1.0;  // a converged estimate this close to the truth is a correct fix [m]
  double wrong_pose_m = 5.0;   // a converged estimate further from the truth is on a wrong pose [m]
  void validate() const;
};

/// One row of the matched time series (every estimate inside the truth's time range).
struct TraceRow {
  double t_s = 0.0;
  double truth_x_m = 0.0, truth_y_m = 0.0, truth_heading_rad = 0.0;
  double estimate_x_m = 0.0, estimate_y_m = 0.0;
  bool has_heading = false;
  double estimate_heading_rad = 0.0;
  double error_m = 0.0;
  double heading_error_rad = 0.0;  ///< 0 without a heading
  bool converged = false;
  bool scored = false;               ///< at or after the first convergence
  std::optional<double> nees;        ///< none without a usable covariance
};

struct LocalizationMetrics {
  std::size_t estimate_samples = 0;
  std::size_t truth_samples = 0;
  std::size_t matched_samples = 0;   // estimates inside the truth's time range
  std::size_t scored_samples = 0;    // of those, from the first convergence on
  std::size_t nees_skipped = 0;      // scored samples without a positive-definite covariance
  std::size_t rpe_pairs = 0;
  std::optional<double> ate_rmse_m, median_error_m, max_error_m, final_error_m, heading_rmse_rad;
  std::optional<double> convergence_time_s, converged_fraction, mode_fraction_tracking, mode_fraction_search;
  std::optional<double> rpe_rmse_m, nees_mean;
  /// Fix times (see the header): none without a matched sample; no correct fix, none.
  std::optional<double> time_to_correct_fix_s, wrong_converged_s, longest_wrong_converged_s;
  /// Why metrics are missing (empty when all are present); the first reason found.
  std::string reason;
  /// The matched rows (compute_localization_metrics only; a LocalizationAccumulator hands them to
  /// its row sink instead).
  std::vector<TraceRow> trace;
};

/// All metrics at once. `truth` and `estimates` are sorted by time here (copies, stably: ties keep
/// their order) and fed to a LocalizationAccumulator; `trace` holds its rows.
[[nodiscard]] LocalizationMetrics compute_localization_metrics(std::vector<TruthPose2> truth,
                                                               std::vector<EstimatePose2> estimates,
                                                               const MetricsOptions& options = {});

/// The metrics of compute_localization_metrics, computed as the samples come, in bounded memory.
///
/// Each stream must come in time order (ties allowed, kept in arrival order); a sample earlier
/// than the last one of its stream is refused (add_* returns false, it counts nowhere), the
/// streams may lag each other by any amount (truth arriving late in bursts, say). An estimate is
/// matched, in arrival order, as soon as a truth sample later than it exists (or at the end: an
/// estimate at the last truth time takes that sample, one after it none), and once it is known
/// whether it is scored (at or after the first converged estimate; before any has converged, an
/// estimate is unscored once a later one has come).
///
/// Retained: the truth from the last sample at or before the oldest unmatched estimate (with none
/// unmatched, the newest estimate) on, since a later estimate may need it: all of it before the
/// first estimate arrives, and the truth of a gap in the estimates until the next one comes; the
/// estimates not matched yet (those later than the newest truth: the truth's lag); the scored
/// samples of the last rpe_delta_m x (1 + rpe_tolerance) of truth travel, waiting for their RPE
/// partner (more while the rover stands still); and one double per scored estimate, for the
/// median (an exact median needs them all). result() is cheap: it finalizes a copy of the small
/// state, with the median from two heaps in O(1).
class LocalizationAccumulator {
 public:
  using RowSink = std::function<void(const TraceRow&)>;

  explicit LocalizationAccumulator(const MetricsOptions& options = {});

  /// Adds a truth sample; false (ignored) when earlier than the last one, or after end_truth().
  bool add_truth(const TruthPose2& p);
  /// Adds an estimate; false (ignored) when earlier than the last one, or after end_estimates().
  bool add_estimate(const EstimatePose2& e);
  /// No more truth (e.g. none connected): estimates are matched against what there is.
  void end_truth();
  /// No more estimates: nothing more needs the truth.
  void end_estimates();
  /// Called with each matched estimate's row, in time order, when it is matched (not by result()).
  void set_row_sink(RowSink sink) { sink_ = std::move(sink); }

  /// The metrics as if both streams ended now (`trace` empty).
  [[nodiscard]] LocalizationMetrics result() const;
  /// Ends both streams (the remaining rows go to the sink) and returns result().
  LocalizationMetrics finish();

  [[nodiscard]] std::size_t truth_samples() const { return state_.truth_samples; }
  [[nodiscard]] std::size_t estimate_samples() const { return state_.estimate_samples; }
  /// Truth samples held (the interpolation window).
  [[nodiscard]] std::size_t retained_truth() const { return state_.window.size(); }
  /// Estimates waiting for a later truth sample (or to know whether they are scored).
  [[nodiscard]] std::size_t pending_estimates() const { return state_.pending.size(); }
  /// Scored samples waiting for their RPE partner.
  [[nodiscard]] std::size_t retained_rpe() const { return state_.rpe.size(); }
  /// Scored errors kept for the median (8 bytes each).
  [[nodiscard]] std::size_t retained_errors() const { return median_.lower.size() + median_.upper.size(); }

 private:
  struct TruthAt {
    TruthPose2 pose;
    double s_m = 0.0;  // path length from the first truth sample
  };
  struct Scored {
    TruthPose2 truth;
    EstimatePose2 estimate;
    double s_m = 0.0;
  };
  /// The exact median of everything added: the lower half in a max-heap, the upper in a min-heap.
  struct RunningMedian {
    std::vector<double> lower, upper;
    void add(double v);
    [[nodiscard]] std::optional<double> value(std::span<const double> extra) const;
  };
  struct State {
    std::size_t estimate_samples = 0, truth_samples = 0;
    bool truth_ended = false, estimates_ended = false;
    // Estimates: time span, convergence and modes.
    double t_first = 0.0, t_last = 0.0;
    bool last_converged = false;
    double converged_s = 0.0;
    std::size_t converged_count = 0;
    std::optional<double> t_converged;
    // Truth.
    double first_truth_t = 0.0, last_truth_t = 0.0;
    std::deque<TruthAt> window;  // never empty once a truth sample came
    std::deque<EstimatePose2> pending;
    // Matched and scored.
    std::size_t matched = 0, scored = 0, nees_skipped = 0;
    double error_sq_sum = 0.0, max_error = 0.0, final_error = 0.0;
    std::size_t heading_count = 0;
    double heading_sq_sum = 0.0;
    std::size_t nees_count = 0;
    double nees_sum = 0.0;
    // Fix times: the last matched sample, whether it was converged on a wrong pose.
    bool row_wrong = false;
    double row_t = 0.0;
    double wrong_s = 0.0, wrong_run_s = 0.0, longest_wrong_s = 0.0;
    std::optional<double> t_correct;
    // RPE: scored samples from the oldest without a partner on; rpe_j = its candidate partner.
    std::deque<Scored> rpe;
    std::size_t rpe_j = 0;
    std::size_t rpe_pairs = 0;
    double rpe_sq_sum = 0.0;
  };

  static void drain(State& s, const MetricsOptions& options, RunningMedian* store, std::vector<double>* extra,
                    const RowSink* sink);
  static void advance_rpe(State& s, const MetricsOptions& options);
  static void trim_truth(State& s);
  [[nodiscard]] static LocalizationMetrics metrics_of(const State& s, const MetricsOptions& options,
                                                      const RunningMedian& errors, std::span<const double> extra);

  MetricsOptions options_;
  State state_;
  RunningMedian median_;
  RowSink sink_;
};

}  // namespace vtb::experiment
