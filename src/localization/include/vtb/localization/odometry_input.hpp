#pragma once
// OdometryInput: turns a stream of time-stamped velocity samples (v, omega) into the filter's
// predict() calls, the way real odometry logs need it:
//
//   hold      a sample's (v, omega) holds until the next sample (gaps of up to a second or more
//             in the log keep the last command instead of stopping the robot); `max_hold_s`
//             optionally stops a robot whose last sample is too old;
//   delay     a sample stamped t takes effect at t + command_delay_s (logged velocity *commands*
//             lead the motion they cause; MRCLAM: about 0.25 s);
//   steps     the held commands are integrated exactly (arcs at constant v, omega: arc_increment,
//             composed across sample changes) into increments of at most max_step_s, each one
//             predict(delta, dt).
//
// Typical use: add() every odometry sample as it arrives; before each local landmark map,
// advance_to(t_sighting, filter) and then filter.update(map). A consumer that wants the motion cut
// into the same max_step_s increments however often it looks (the Visual GPS component: its
// updates do not cut a step short) calls integrate_to() instead, which keeps the remainder
// pending (pending(): the motion since the last predict) until flush() or the next full step.
// Samples must arrive in non-decreasing time order and advance_to() times must not decrease;
// an older sample is counted (rejected_samples) and ignored.

#include <cstddef>
#include <deque>
#include <functional>
#include <limits>
#include <optional>

#include "vtb/core/geometry.hpp"

namespace vtb::localization {

class ParticleFilter;

struct OdometryInputOptions {
  /// A sample stamped t takes effect at t + command_delay_s [s], >= 0 (0 = measured velocities).
  double command_delay_s = 0.0;
  /// Increments passed to predict() span at most this [s], > 0.
  double max_step_s = 0.1;
  /// A held sample older than this (after the delay) counts as a stop (v = omega = 0) [s], >= 0;
  /// infinity = hold the last sample indefinitely.
  double max_hold_s = std::numeric_limits<double>::infinity();

  /// Throws InputError naming the first bad field.
  void validate() const;
};

class OdometryInput {
 public:
  explicit OdometryInput(OdometryInputOptions options = {});

  /// One odometry sample (forward speed [m/s], turn rate [rad/s]) stamped t [s]. The first sample
  /// sets the start time (the robot is still until the first sample takes effect). Non-finite
  /// values and samples older than the last one are counted and ignored.
  void add(double t_s, double v_mps, double omega_radps);

  /// Integrates the held samples up to t [s] into filter.predict() calls (increments of at most
  /// max_step_s; the remainder is flushed too, so the filter is exactly at t afterwards).
  /// `on_step(t)` (optional) is called after every full max_step_s increment, e.g. to record the
  /// estimate at a regular rate. A t before the current time does nothing.
  void advance_to(double t_s, ParticleFilter& filter, const std::function<void(double)>& on_step = {});
  /// As advance_to(), but the part of the motion that does not fill a max_step_s increment stays
  /// pending (pending()) for the next call or flush().
  void integrate_to(double t_s, ParticleFilter& filter, const std::function<void(double)>& on_step = {});
  /// Hands the pending motion to the filter (one predict() of less than max_step_s; none if empty).
  void flush(ParticleFilter& filter);
  /// The motion integrated but not yet handed to the filter: an increment in the robot frame at the
  /// last predict, over pending_dt_s().
  [[nodiscard]] const Pose2& pending() const { return pending_; }
  [[nodiscard]] double pending_dt_s() const { return pending_dt_; }

  /// Current time [s] (nullopt before the first sample or advance_to()).
  [[nodiscard]] std::optional<double> time() const { return t_; }
  /// The (v, omega) in effect now.
  [[nodiscard]] double v_mps() const { return v_; }
  [[nodiscard]] double omega_radps() const { return omega_; }
  /// Samples ignored: non-finite values or time, or older than the previous sample.
  [[nodiscard]] std::size_t rejected_samples() const { return rejected_nonfinite_ + rejected_out_of_order_; }
  [[nodiscard]] std::size_t rejected_nonfinite() const { return rejected_nonfinite_; }
  [[nodiscard]] std::size_t rejected_out_of_order() const { return rejected_out_of_order_; }
  /// Times a moving command (v or omega not 0) was stopped because it was held max_hold_s.
  [[nodiscard]] std::size_t hold_expirations() const { return hold_expirations_; }
  [[nodiscard]] const OdometryInputOptions& options() const { return options_; }

 private:
  struct Sample {
    double t_effective, v, omega;
  };

  OdometryInputOptions options_;
  std::deque<Sample> queue_;  // samples not yet in effect, by effective time
  std::optional<double> t_;
  double last_sample_t_ = -std::numeric_limits<double>::infinity();
  double v_ = 0.0, omega_ = 0.0;
  double in_effect_since_ = -std::numeric_limits<double>::infinity();
  Pose2 pending_;  // increment since the last predict, robot frame at that time
  double pending_dt_ = 0.0;
  std::size_t rejected_nonfinite_ = 0;
  std::size_t rejected_out_of_order_ = 0;
  std::size_t hold_expirations_ = 0;
};

}  // namespace vtb::localization
