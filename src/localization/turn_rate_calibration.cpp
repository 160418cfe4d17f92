#include "vtb/localization/turn_rate_calibration.hpp"

#include <algorithm>
#include <cmath>

#include "option_checks.hpp"

namespace vtb::localization {

void TurnRateCalibrationOptions::validate() const {
  detail::require_positive("turn_rate_calibration.min_turn_rad", min_turn_rad);
  detail::require_positive("turn_rate_calibration.max_interval_s", max_interval_s);
  detail::require_positive("turn_rate_calibration.max_heading_spread_rad", max_heading_spread_rad);
  detail::require_positive("turn_rate_calibration.measurement_sigma_rad", measurement_sigma_rad);
  detail::require_positive("turn_rate_calibration.prior_scale_sigma", prior_scale_sigma);
  detail::require_positive("turn_rate_calibration.prior_bias_sigma_radps", prior_bias_sigma_radps);
  detail::require_rate("turn_rate_calibration.forgetting", forgetting);
  detail::require_positive("turn_rate_calibration.max_innovation_rad", max_innovation_rad);
  detail::require_positive("turn_rate_calibration.max_scale_change", max_scale_change);
  detail::require_positive("turn_rate_calibration.max_abs_bias_radps", max_abs_bias_radps);
}

TurnRateCalibration::TurnRateCalibration(TurnRateCalibrationOptions options, double scale_mean)
    : options_(options), scale_mean_(scale_mean), scale_(scale_mean) {
  options_.validate();
  detail::require_positive("omega_scale_mean", scale_mean);
  p_[0] = options_.prior_scale_sigma * options_.prior_scale_sigma;
  p_[1] = 0.0;
  p_[2] = options_.prior_bias_sigma_radps * options_.prior_bias_sigma_radps;
}

void TurnRateCalibration::integrate(const Pose2& delta_odometry, double dt_s) {
  if (!anchor_valid_) return;
  acc_turn_ += delta_odometry.theta;
  acc_time_ += dt_s;
}

Pose2 TurnRateCalibration::calibrated(const Pose2& delta, double dt_s) const {
  const double turn = scale_ * delta.theta + bias_radps_ * dt_s;
  const double extra = 0.5 * (turn - delta.theta);
  const double ce = std::cos(extra), se = std::sin(extra);
  return Pose2{ce * delta.x - se * delta.y, se * delta.x + ce * delta.y, turn};
}

bool TurnRateCalibration::update(bool restart, bool tracking, double heading_rad, double heading_spread_rad) {
  const TurnRateCalibrationOptions& o = options_;
  if (!o.estimate) return false;
  if (restart || !tracking) {
    anchor_valid_ = false;
    return false;
  }
  if (!(heading_spread_rad < o.max_heading_spread_rad)) return false;
  if (anchor_valid_ && std::abs(acc_turn_) < o.min_turn_rad && acc_time_ < o.max_interval_s) return false;
  const bool used = anchor_valid_ && use_sample(heading_rad);
  anchor_valid_ = true;  // the next sample starts here
  anchor_heading_ = heading_rad;
  acc_turn_ = 0.0;
  acc_time_ = 0.0;
  return used;
}

bool TurnRateCalibration::use_sample(double heading_rad) {
  const TurnRateCalibrationOptions& o = options_;
  // Heading change = scale * turn + bias * time (+ noise): one Kalman / RLS step.
  const double h0 = acc_turn_, h1 = acc_time_;
  const double predicted = scale_ * h0 + bias_radps_ * h1;
  const double innovation = wrap_angle(wrap_angle(heading_rad - anchor_heading_) - predicted);
  if (!(std::abs(innovation) < o.max_innovation_rad)) return false;
  double& pss = p_[0];
  double& psb = p_[1];
  double& pbb = p_[2];
  pss /= o.forgetting;
  psb /= o.forgetting;
  pbb /= o.forgetting;
  const double ph0 = pss * h0 + psb * h1, ph1 = psb * h0 + pbb * h1;
  const double var = h0 * ph0 + h1 * ph1 + o.measurement_sigma_rad * o.measurement_sigma_rad;
  const double k0 = ph0 / var, k1 = ph1 / var;
  scale_ = std::clamp(scale_ + k0 * innovation, scale_mean_ - o.max_scale_change, scale_mean_ + o.max_scale_change);
  bias_radps_ = std::clamp(bias_radps_ + k1 * innovation, -o.max_abs_bias_radps, o.max_abs_bias_radps);
  pss -= k0 * ph0;
  psb -= k0 * ph1;
  pbb -= k1 * ph1;
  return true;
}

}  // namespace vtb::localization
