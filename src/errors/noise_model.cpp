#include "vtb/errors/noise_model.hpp"

#include <fmt/format.h>

#include <cmath>

#include "vtb/core/error.hpp"

namespace vtb::errors {

namespace {
void require(bool ok, const char* field, const char* what, double value) {
  if (!ok) throw InputError(fmt::format("noise model: {} must be {} (got {})", field, what, value));
}
}  // namespace

void NoiseOptions::validate() const {
  require(std::isfinite(sigma) && sigma >= 0.0, "sigma", ">= 0", sigma);
  require(std::isfinite(sigma_per_unit) && sigma_per_unit >= 0.0, "sigma_per_unit", ">= 0", sigma_per_unit);
  require(std::isfinite(noise_density) && noise_density >= 0.0, "noise_density", ">= 0", noise_density);
  require(std::isfinite(bias), "bias", "finite", bias);
  require(std::isfinite(drift_sigma) && drift_sigma >= 0.0, "drift_sigma", ">= 0", drift_sigma);
  require(std::isfinite(drift_tau_s) && drift_tau_s > 0.0, "drift_tau_s", "> 0", drift_tau_s);
  require(std::isfinite(random_walk) && random_walk >= 0.0, "random_walk", ">= 0", random_walk);
  require(std::isfinite(resolution) && resolution >= 0.0, "resolution", ">= 0", resolution);
}

bool NoiseOptions::is_identity() const {
  return sigma == 0.0 && sigma_per_unit == 0.0 && noise_density == 0.0 && bias == 0.0 && drift_sigma == 0.0 &&
         random_walk == 0.0 && resolution == 0.0;
}

NoiseModel::NoiseModel(NoiseOptions options) : options_(options) { options_.validate(); }

void NoiseModel::reset(RandomStream& rng) {
  drift_ = options_.drift_sigma > 0.0 ? options_.drift_sigma * rng.normal() : 0.0;
  walk_ = 0.0;
}

void NoiseModel::advance(double dt_s, RandomStream& rng) {
  if (!(dt_s > 0.0)) return;
  if (options_.drift_sigma > 0.0) {
    const double a = std::exp(-dt_s / options_.drift_tau_s);
    // sqrt(1 - a²) via expm1 keeps precision for Δt << τ.
    const double q = std::sqrt(-std::expm1(-2.0 * dt_s / options_.drift_tau_s));
    drift_ = a * drift_ + options_.drift_sigma * q * rng.normal();
  }
  if (options_.random_walk > 0.0) walk_ += options_.random_walk * std::sqrt(dt_s) * rng.normal();
}

double NoiseModel::white_sigma(double value, double dt_s) const {
  const double s = options_.sigma + options_.sigma_per_unit * std::abs(value);
  if (options_.noise_density > 0.0 && dt_s > 0.0) {
    return std::sqrt(s * s + options_.noise_density * options_.noise_density / dt_s);
  }
  return s;
}

double NoiseModel::quantize(double value) const {
  if (options_.resolution <= 0.0) return value;
  return options_.resolution * std::round(value / options_.resolution);
}

double NoiseModel::corrupt(double value, double dt_s, RandomStream& rng) const {
  double y = value + offset();
  const double s = white_sigma(value, dt_s);
  if (s > 0.0) y += s * rng.normal();
  return quantize(y);
}

double NoiseModel::apply(double value, double dt_s, RandomStream& rng) {
  advance(dt_s, rng);
  return corrupt(value, dt_s, rng);
}

EpisodeProcess::EpisodeProcess(double rate_hz, double mean_duration_s)
    : rate_hz_(rate_hz), mean_duration_s_(mean_duration_s) {
  if (!std::isfinite(rate_hz) || rate_hz < 0.0) throw InputError(fmt::format("episode rate must be >= 0 (got {})", rate_hz));
  if (!std::isfinite(mean_duration_s) || mean_duration_s <= 0.0) {
    throw InputError(fmt::format("episode mean duration must be > 0 s (got {})", mean_duration_s));
  }
}

double EpisodeProcess::stationary_fraction() const {
  const double ld = rate_hz_ * mean_duration_s_;
  return ld / (1.0 + ld);
}

void EpisodeProcess::reset(TimeNs t0, RandomStream& rng) {
  started_ = true;
  episodes_ = 0;
  if (rate_hz_ <= 0.0) {
    active_ = false;
    next_switch_ = kTimeMax;
    return;
  }
  // Exponential holding times are memoryless: the residual time of the current state is again
  // exponential with the same mean, so this start is exactly stationary.
  active_ = rng.bernoulli(stationary_fraction());
  if (active_) ++episodes_;
  const double hold_s = active_ ? rng.exponential(1.0 / mean_duration_s_) : rng.exponential(rate_hz_);
  next_switch_ = t0 + seconds_to_ns(hold_s);
}

void EpisodeProcess::switch_state(RandomStream& rng) {
  active_ = !active_;
  if (active_) ++episodes_;
  const double hold_s = active_ ? rng.exponential(1.0 / mean_duration_s_) : rng.exponential(rate_hz_);
  // At least 1 ns so that the loop in active() always advances.
  next_switch_ += std::max<TimeNs>(1, seconds_to_ns(hold_s));
}

bool EpisodeProcess::active(TimeNs t, RandomStream& rng) {
  if (!started_) reset(t, rng);
  while (next_switch_ <= t) switch_state(rng);
  return active_;
}

}  // namespace vtb::errors
