#include "vtb/errors/sensor_models.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "vtb/core/error.hpp"

namespace vtb::errors {

// ---- error.scalar_noise ----

ScalarNoise::ScalarNoise(const ComponentContext& ctx) : ErrorModel(ctx) {}

void ScalarNoise::start(TimeNs) {
  model_ = NoiseModel(noise_.options());
  noise_rng_ = rng().fork("noise");
  model_.reset(noise_rng_);
}

std::optional<Scalar> ScalarNoise::process(const Sample<Scalar>& in) {
  const bool first = first_sample();
  const double dt = interval_s(in.stamp);
  model_.advance(dt, noise_rng_);
  const double density_dt = first || dt <= 0.0 ? 1.0 / nominal_rate_.value() : dt;
  return Scalar{model_.corrupt(in->value, density_dt, noise_rng_)};
}

// ---- error.gps ----

GpsErrors::GpsErrors(const ComponentContext& ctx) : ErrorModel(ctx) {}

void GpsErrors::start(TimeNs) {
  for (std::size_t a = 0; a < 3; ++a) {
    NoiseOptions o;
    o.sigma = a < 2 ? sigma_h_.value() : sigma_v_.value();
    o.drift_sigma = drift_sigma_.value();
    o.drift_tau_s = drift_tau_.value();
    axis_[a] = NoiseModel(o);
  }
  outages_ = EpisodeProcess(outage_rate_.value(), outage_duration_.value());
  multipath_ = EpisodeProcess(multipath_rate_.value(), multipath_duration_.value());
  noise_rng_ = rng().fork("noise");
  outage_rng_ = rng().fork("outages");
  multipath_rng_ = rng().fork("multipath");
  for (auto& m : axis_) m.reset(noise_rng_);
  jump_ = {0.0, 0.0};
  jump_episode_ = 0;
  fixes_ = outage_fixes_ = multipath_fixes_ = 0;
}

std::optional<GpsFix> GpsErrors::process(const Sample<GpsFix>& in) {
  const double dt = interval_s(in.stamp);
  for (auto& m : axis_) m.advance(dt, noise_rng_);
  // Both processes run on the stamps whatever the fix says, so outages do not shift multipath.
  const bool outage = outages_.active(in.stamp, outage_rng_);
  const bool multipath = multipath_.active(in.stamp, multipath_rng_);
  if (multipath && multipath_.episodes() != jump_episode_) {
    jump_episode_ = multipath_.episodes();
    jump_ = {multipath_sigma_.value() * multipath_rng_.normal(), multipath_sigma_.value() * multipath_rng_.normal()};
  }
  GpsFix fix = *in.payload;
  if (fix.status == GpsFix::Status::kNoFix) return fix;
  ++fixes_;
  if (outage) {
    ++outage_fixes_;
    if (outage_mode_.value() == "drop") return std::nullopt;
    GpsFix none;  // status no_fix, no position, no heading
    return none;
  }
  for (std::size_t a = 0; a < 3; ++a) fix.position[a] = axis_[a].corrupt(fix.position[a], 0.0, noise_rng_);
  if (multipath) {
    ++multipath_fixes_;
    fix.position[0] += jump_[0];
    fix.position[1] += jump_[1];
  }
  const double vh = sigma_h_.value() * sigma_h_.value() + drift_sigma_.value() * drift_sigma_.value();
  const double vv = sigma_v_.value() * sigma_v_.value() + drift_sigma_.value() * drift_sigma_.value();
  fix.covariance[0] += vh;
  fix.covariance[4] += vh;
  fix.covariance[8] += vv;
  return fix;
}

nlohmann::json GpsErrors::report() const {
  return {{"fixes", fixes_}, {"outage_fixes", outage_fixes_}, {"multipath_fixes", multipath_fixes_}};
}

// ---- error.compass ----

CompassErrors::CompassErrors(const ComponentContext& ctx) : ErrorModel(ctx) {}

void CompassErrors::start(TimeNs) {
  model_ = NoiseModel(noise_.options());
  noise_rng_ = rng().fork("noise");
  step_rng_ = rng().fork("steps");
  model_.reset(noise_rng_);
  phase_ = 2.0 * std::numbers::pi * rng().fork("phase").uniform();
  step_bias_ = 0.0;
  next_step_ = kTimeMax;
  started_ = false;
}

std::optional<CompassHeading> CompassErrors::process(const Sample<CompassHeading>& in) {
  const TimeNs t = in.stamp;
  if (!started_) {
    started_ = true;
    if (step_rate_.value() > 0.0) next_step_ = t + seconds_to_ns(step_rng_.exponential(step_rate_.value()));
  }
  while (next_step_ <= t) {
    step_bias_ += step_sigma_.value() * step_rng_.normal();
    next_step_ += std::max<TimeNs>(1, seconds_to_ns(step_rng_.exponential(step_rate_.value())));
  }
  model_.advance(interval_s(t), noise_rng_);
  const double sine =
      sine_amplitude_.value() * std::sin(2.0 * std::numbers::pi * ns_to_seconds(t) / sine_period_.value() + phase_);
  CompassHeading out = *in.payload;
  out.heading_rad = wrap_angle(model_.corrupt(in->heading_rad + step_bias_ + sine, 0.0, noise_rng_));
  const double s = noise_.sigma->value();
  out.variance_rad2 += s * s;
  return out;
}

// ---- error.odometry ----

OdometryErrors::OdometryErrors(const ComponentContext& ctx) : ErrorModel(ctx) {}

void OdometryErrors::start(TimeNs) {
  v_model_ = NoiseModel(v_noise_.options());
  w_model_ = NoiseModel(w_noise_.options());
  v_rng_ = rng().fork("v");
  w_rng_ = rng().fork("w");
  v_model_.reset(v_rng_);
  w_model_.reset(w_rng_);
}

std::optional<Odometry> OdometryErrors::process(const Sample<Odometry>& in) {
  const bool first = first_sample();
  const double dt = interval_s(in.stamp);
  Odometry out = *in.payload;
  out.linear_velocity_mps = v_model_.apply((1.0 + scale_error_.value()) * in->linear_velocity_mps, dt, v_rng_);
  out.angular_velocity_radps = w_model_.apply(in->angular_velocity_radps + rate_bias_.value(), dt, w_rng_);
  if (first) {
    pose_ = in->pose;
    distance_m_ = in->distance_m;
  } else if (dt > 0.0) {
    // Exact integration of a constant (v, ω) over dt: an arc (a straight line for ω = 0).
    const double v = out.linear_velocity_mps;
    pose_ = pose_ * arc_increment(v, out.angular_velocity_radps, dt);
    distance_m_ += std::abs(v) * dt;
  }
  out.pose = pose_;
  out.distance_m = distance_m_;
  return out;
}

// ---- error.imu ----

ImuErrors::ImuErrors(const ComponentContext& ctx) : ErrorModel(ctx) {}

void ImuErrors::configure() {
  if (gyro_bias_.value().size() != 3 || accel_bias_.value().size() != 3) {
    throw InputError("gyro_bias_radps and accel_bias_mps2 need three values (x, y, z)");
  }
}

void ImuErrors::start(TimeNs) {
  static constexpr std::array<const char*, 6> kNames{"gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"};
  for (std::size_t a = 0; a < 3; ++a) {
    NoiseOptions g = gyro_.options();
    g.bias = gyro_bias_.value()[a];
    gyro_axis_[a] = NoiseModel(g);
    NoiseOptions f = accel_.options();
    f.bias = accel_bias_.value()[a];
    accel_axis_[a] = NoiseModel(f);
  }
  for (std::size_t k = 0; k < 6; ++k) axis_rng_[k] = rng().fork(kNames[k]);
  for (std::size_t a = 0; a < 3; ++a) {
    gyro_axis_[a].reset(axis_rng_[a]);
    accel_axis_[a].reset(axis_rng_[3 + a]);
  }
  last_dt_s_ = 1.0 / nominal_rate_.value();
}

std::optional<ImuSample> ImuErrors::process(const Sample<ImuSample>& in) {
  const double dt = interval_s(in.stamp);
  if (dt > 0.0) last_dt_s_ = dt;
  ImuSample out = *in.payload;
  for (std::size_t a = 0; a < 3; ++a) {
    gyro_axis_[a].advance(dt, axis_rng_[a]);
    out.angular_velocity_radps[a] = gyro_axis_[a].corrupt(in->angular_velocity_radps[a], last_dt_s_, axis_rng_[a]);
    accel_axis_[a].advance(dt, axis_rng_[3 + a]);
    out.specific_force_mps2[a] = accel_axis_[a].corrupt(in->specific_force_mps2[a], last_dt_s_, axis_rng_[3 + a]);
  }
  return out;
}

}  // namespace vtb::errors
