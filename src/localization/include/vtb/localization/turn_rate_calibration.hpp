#pragma once
// TurnRateCalibration: online calibration of the odometry's turn rate,
//
//   omega_true = scale * omega + bias,
//
// by recursive least squares (with forgetting) of the filter's own heading change between two
// confident tracking updates against the odometry turn h0 and the time h1 integrated over the
// same interval: heading change = scale * h0 + bias * h1 + noise. A sample spans at least
// `min_turn_rad` of odometry turn or `max_interval_s`; it starts and ends only while the heading
// spread is below `max_heading_spread_rad`; one further off its prediction than
// `max_innovation_rad` is skipped. Uses only the odometry and the filter's estimates, never
// ground truth. The calibrated turn then drives the motion model (calibrated()); a per-particle
// scale, if estimated too, acts relative to it.

#include <array>

#include "vtb/core/geometry.hpp"

namespace vtb::localization {

struct TurnRateCalibrationOptions {
  bool estimate = false;                  ///< calibrate the turn rate at all
  double min_turn_rad = 1.0;              ///< a sample spans at least this |odometry turn| ... , > 0
  double max_interval_s = 20.0;           ///< ... or this long, whichever comes first [s], > 0
  double max_heading_spread_rad = 0.05;   ///< samples start and end only below this spread, > 0
  double measurement_sigma_rad = 0.06;    ///< heading-change noise of one sample, > 0
  double prior_scale_sigma = 0.05;        ///< prior 1-sigma of the scale (mean: the filter's omega_scale_mean), > 0
  double prior_bias_sigma_radps = 0.003;  ///< prior 1-sigma of the bias (mean 0) [rad/s], > 0
  double forgetting = 0.995;              ///< information kept per sample, in (0, 1]
  double max_innovation_rad = 0.4;        ///< samples further off the prediction are skipped, > 0
  double max_scale_change = 0.2;          ///< clamp of |scale - omega_scale_mean|, > 0
  double max_abs_bias_radps = 0.02;       ///< clamp of |bias| [rad/s], > 0

  /// Throws InputError naming the first bad field ("turn_rate_calibration.<field>").
  void validate() const;
};

class TurnRateCalibration {
 public:
  /// `scale_mean`: the prior mean of the scale (ParticleFilterOptions::omega_scale_mean), > 0.
  /// Throws InputError for invalid options.
  explicit TurnRateCalibration(TurnRateCalibrationOptions options = {}, double scale_mean = 1.0);

  [[nodiscard]] bool enabled() const { return options_.estimate; }

  /// Odometry: integrates the turn of one increment (robot frame) over dt [s] into the current
  /// sample, if one has started.
  void integrate(const Pose2& delta_odometry, double dt_s);
  /// The increment with the calibrated turn (scale * turn + bias * dt); the chord turns by half
  /// the difference.
  [[nodiscard]] Pose2 calibrated(const Pose2& delta_odometry, double dt_s) const;

  /// An update with observations (nothing when `estimate` is off). `restart` (a new belief:
  /// converged or re-initialized in this update) or not `tracking`: the current sample is
  /// dropped. Otherwise, at a confident estimate (heading spread below the limit) a sample that
  /// is long enough is used and the next one starts. True = a sample was used.
  bool update(bool restart, bool tracking, double heading_rad, double heading_spread_rad);
  /// A new belief (initialization): the current sample is dropped; the estimate stays.
  void restart() { anchor_valid_ = false; }

  [[nodiscard]] double scale() const { return scale_; }
  [[nodiscard]] double bias_radps() const { return bias_radps_; }
  /// Covariance of (scale, bias): [0] scale-scale, [1] scale-bias, [2] bias-bias.
  [[nodiscard]] const std::array<double, 3>& covariance() const { return p_; }
  [[nodiscard]] const TurnRateCalibrationOptions& options() const { return options_; }

 private:
  // One RLS step with the sample that ends at `heading_rad`; false = skipped (innovation).
  bool use_sample(double heading_rad);

  TurnRateCalibrationOptions options_;
  double scale_mean_ = 1.0;
  double scale_ = 1.0, bias_radps_ = 0.0;
  std::array<double, 3> p_{};  // covariance ss, sb, bb
  bool anchor_valid_ = false;      // a sample has started at anchor_heading_
  double anchor_heading_ = 0.0, acc_turn_ = 0.0, acc_time_ = 0.0;
};

}  // namespace vtb::localization
