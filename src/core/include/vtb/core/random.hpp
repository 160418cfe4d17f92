#pragma once
// Seeded random streams. There is no global generator in vtb: every component owns a
// RandomStream derived from the scenario seed and its own name, so adding a component never
// changes the numbers another component draws, and the same seed replays a run exactly.
//
// The generator is xoshiro256** (Blackman & Vigna) seeded through splitmix64; the distributions
// are implemented here rather than taken from <random>, whose distribution algorithms differ
// between standard libraries: vtb's streams are bit-identical on every platform.

#include <array>
#include <cstdint>
#include <string_view>

namespace vtb {

/// 64-bit FNV-1a hash of a string (stable across platforms and runs).
[[nodiscard]] std::uint64_t stable_hash(std::string_view text);

/// The seed of the stream called `name` under the scenario seed `scenario_seed`.
[[nodiscard]] std::uint64_t derive_seed(std::uint64_t scenario_seed, std::string_view name);

class RandomStream {
 public:
  using result_type = std::uint64_t;

  explicit RandomStream(std::uint64_t seed = 0);

  /// A child stream for a named purpose ("beam_noise", "dropouts"...), independent of this one.
  [[nodiscard]] RandomStream fork(std::string_view purpose) const;

  [[nodiscard]] std::uint64_t seed() const { return seed_; }

  /// Next raw 64-bit value (UniformRandomBitGenerator interface).
  result_type operator()();
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }

  /// Uniform in [0, 1), 53 random bits.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi);
  /// Uniform integer in [0, n) without modulo bias; n > 0.
  std::uint64_t uniform_index(std::uint64_t n);
  /// Standard normal N(0, 1) (Marsaglia polar method, spare value cached).
  double normal();
  /// N(mean, sigma^2).
  double normal(double mean, double sigma) { return mean + sigma * normal(); }
  /// true with probability p.
  bool bernoulli(double p) { return uniform() < p; }
  /// Exponential with the given rate (1/mean), rate > 0.
  double exponential(double rate);
  /// Poisson-distributed count with the given mean (mean >= 0).
  std::uint64_t poisson(double mean);

 private:
  std::uint64_t seed_;
  std::array<std::uint64_t, 4> s_{};
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace vtb
