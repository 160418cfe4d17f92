#pragma once
// The pure noise models behind the error components (no ports, no board): they take a value,
// the time since the previous sample and a random stream, and return the corrupted value.
//
// NoiseModel is the one well-tested scalar model (after gz-sensors' GaussianNoiseModel, written
// anew): an ideal value x becomes
//
//   y = Q( x + bias + drift_k + walk_k + σ(x, Δt) · n_k ),   n_k ~ N(0, 1)
//   σ(x, Δt)² = (sigma + sigma_per_unit · |x|)² + noise_density² / Δt
//   drift_k  = e^{-Δt/τ} drift_{k-1} + drift_sigma · sqrt(1 − e^{-2Δt/τ}) · w_k   (first-order
//              Gauss–Markov, exact discretization; drift_0 drawn from its stationary N(0, drift_sigma²))
//   walk_k   = walk_{k-1} + random_walk · sqrt(Δt) · v_k                          (walk_0 = 0)
//   Q(y)     = resolution · round(y / resolution)      (identity when resolution = 0)
//
// The correlated states (drift, walk) advance once per sample (advance()); the white part is
// drawn per value (corrupt()), so one model can serve a whole laser scan: one drift shared by
// all beams, independent white noise per beam.
//
// EpisodeProcess is an alternating renewal process in continuous time: episodes (outages,
// dropout bursts, multipath) start at a rate λ while none is active and last an exponentially
// distributed time of mean D. Its stationary active fraction is λD / (1 + λD).

#include <cstdint>

#include "vtb/core/random.hpp"
#include "vtb/core/time.hpp"

namespace vtb::errors {

struct NoiseOptions {
  double sigma = 0.0;           ///< white noise standard deviation per sample [unit], >= 0 (default 0: off)
  double sigma_per_unit = 0.0;  ///< growth of σ with |value| [unit/unit], >= 0 (σ = sigma + k·|x|; default 0)
  double noise_density = 0.0;   ///< white noise density [unit/√Hz], >= 0: adds density²/Δt to σ² (default 0)
  double bias = 0.0;            ///< constant offset [unit] (default 0)
  double drift_sigma = 0.0;     ///< stationary σ of the Gauss–Markov drift [unit], >= 0 (default 0: off)
  double drift_tau_s = 100.0;   ///< correlation time τ of the drift [s], > 0 (default 100 s)
  double random_walk = 0.0;     ///< random walk intensity [unit/√s], >= 0: step σ = random_walk·√Δt (default 0)
  double resolution = 0.0;      ///< quantization step [unit], >= 0 (default 0: no quantization)

  /// Throws InputError naming the offending field.
  void validate() const;
  /// True when the model changes nothing (all terms zero).
  [[nodiscard]] bool is_identity() const;
};

class NoiseModel {
 public:
  NoiseModel() = default;  ///< the identity
  explicit NoiseModel(NoiseOptions options);

  [[nodiscard]] const NoiseOptions& options() const { return options_; }

  /// Draws the initial state: drift from its stationary distribution, walk = 0.
  void reset(RandomStream& rng);
  /// Advances drift and random walk by dt_s seconds (dt_s <= 0: no change).
  void advance(double dt_s, RandomStream& rng);
  /// x + bias + drift + walk + white noise, quantized; the correlated states do not move.
  /// dt_s is only used for the noise density term (ignored when dt_s <= 0).
  [[nodiscard]] double corrupt(double value, double dt_s, RandomStream& rng) const;
  /// advance(dt_s) then corrupt(value, dt_s): one sample of a scalar channel.
  double apply(double value, double dt_s, RandomStream& rng);

  /// The standard deviation of the white part for `value` and `dt_s`.
  [[nodiscard]] double white_sigma(double value, double dt_s) const;
  /// Quantizes to the resolution (identity when it is 0).
  [[nodiscard]] double quantize(double value) const;
  [[nodiscard]] double drift() const { return drift_; }
  [[nodiscard]] double walk() const { return walk_; }
  /// bias + drift + walk: the current systematic error.
  [[nodiscard]] double offset() const { return options_.bias + drift_ + walk_; }

 private:
  NoiseOptions options_;
  double drift_ = 0.0;
  double walk_ = 0.0;
};

class EpisodeProcess {
 public:
  /// rate_hz: episode starts per second of non-episode time (0: never); mean_duration_s > 0.
  EpisodeProcess(double rate_hz = 0.0, double mean_duration_s = 1.0);

  /// Starts the process at t0 in its stationary state (active with probability λD/(1+λD)).
  void reset(TimeNs t0, RandomStream& rng);
  /// Whether an episode is active at t. Times must not decrease (an earlier t is treated as the
  /// latest one seen). Starts itself at the first t if reset() was not called.
  bool active(TimeNs t, RandomStream& rng);
  /// Episodes begun so far (including one active at the start); a change means a new episode.
  [[nodiscard]] std::uint64_t episodes() const { return episodes_; }
  /// λD / (1 + λD).
  [[nodiscard]] double stationary_fraction() const;

 private:
  void switch_state(RandomStream& rng);

  double rate_hz_;
  double mean_duration_s_;
  bool started_ = false;
  bool active_ = false;
  TimeNs next_switch_ = kTimeMax;
  std::uint64_t episodes_ = 0;
};

}  // namespace vtb::errors
