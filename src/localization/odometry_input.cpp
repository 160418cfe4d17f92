#include "vtb/localization/odometry_input.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/localization/particle_filter.hpp"

namespace vtb::localization {

void OdometryInputOptions::validate() const {
  if (!(command_delay_s >= 0.0) || !std::isfinite(command_delay_s))
    throw InputError(fmt::format("odometry input option command_delay_s = {} (must be >= 0 and finite)", command_delay_s));
  if (!(max_step_s > 0.0) || !std::isfinite(max_step_s))
    throw InputError(fmt::format("odometry input option max_step_s = {} (must be > 0 and finite)", max_step_s));
  if (!(max_hold_s >= 0.0))
    throw InputError(fmt::format("odometry input option max_hold_s = {} (must be >= 0; infinity = hold)", max_hold_s));
}

OdometryInput::OdometryInput(OdometryInputOptions options) : options_(options) { options_.validate(); }

void OdometryInput::add(double t_s, double v_mps, double omega_radps) {
  if (!std::isfinite(t_s) || !std::isfinite(v_mps) || !std::isfinite(omega_radps)) {
    ++rejected_nonfinite_;
    return;
  }
  if (t_s < last_sample_t_) {
    ++rejected_out_of_order_;
    return;
  }
  last_sample_t_ = t_s;
  if (!t_) t_ = t_s;
  queue_.push_back({t_s + options_.command_delay_s, v_mps, omega_radps});
}

void OdometryInput::flush(ParticleFilter& filter) {
  if (pending_dt_ > 0.0) filter.predict(pending_, pending_dt_);
  pending_ = Pose2{};
  pending_dt_ = 0.0;
}

void OdometryInput::advance_to(double t_s, ParticleFilter& filter, const std::function<void(double)>& on_step) {
  if (!std::isfinite(t_s)) return;
  integrate_to(t_s, filter, on_step);
  flush(filter);
}

void OdometryInput::integrate_to(double t_s, ParticleFilter& filter, const std::function<void(double)>& on_step) {
  if (!std::isfinite(t_s)) return;
  if (!t_) t_ = t_s;
  const double step = options_.max_step_s;
  const bool hold_limited = std::isfinite(options_.max_hold_s);
  while (*t_ < t_s) {
    double t = *t_;
    while (!queue_.empty() && queue_.front().t_effective <= t) {
      v_ = queue_.front().v;
      omega_ = queue_.front().omega;
      in_effect_since_ = queue_.front().t_effective;
      queue_.pop_front();
    }
    double change = queue_.empty() ? std::numeric_limits<double>::infinity() : queue_.front().t_effective;
    if (hold_limited) {
      const double hold_end = in_effect_since_ + options_.max_hold_s;
      if (t >= hold_end) {
        if (v_ != 0.0 || omega_ != 0.0) ++hold_expirations_;
        v_ = omega_ = 0.0;
      } else {
        change = std::min(change, hold_end);
      }
    }
    const double t_next = std::min({t_s, change, t + step - pending_dt_});
    const double dt = t_next - t;
    pending_ = pending_ * arc_increment(v_, omega_, dt);
    pending_dt_ += dt;
    t_ = t_next;
    if (pending_dt_ >= step - 1e-6) {
      flush(filter);
      if (on_step) on_step(t_next);
    }
  }
}

}  // namespace vtb::localization
