// Statistics of the pure noise models with fixed seeds. Tolerances are stated as multiples of
// the standard error (SE) of the estimate; 4 SE fails a correct model about once in 16 000 runs,
// and the seeds are fixed, so the tests are deterministic.

#include <gtest/gtest.h>

#include <cmath>

#include "test_support.hpp"
#include "vtb/core/error.hpp"
#include "vtb/errors/noise_model.hpp"

namespace vtb::errors {
namespace {

using test::stats_of;
using test::variance_se;

TEST(NoiseModel, DefaultIsIdentity) {
  RandomStream rng(1);
  NoiseModel m;
  m.reset(rng);
  EXPECT_TRUE(m.options().is_identity());
  EXPECT_EQ(m.apply(3.25, 0.1, rng), 3.25);
}

TEST(NoiseModel, ValidateRejectsBadOptions) {
  NoiseOptions o;
  o.sigma = -1.0;
  EXPECT_THROW(o.validate(), InputError);
  o = {};
  o.drift_tau_s = 0.0;
  EXPECT_THROW(o.validate(), InputError);
  o = {};
  o.resolution = std::nan("");
  EXPECT_THROW(NoiseModel{o}, InputError);
}

TEST(NoiseModel, WhiteNoiseAndBiasMeanAndVariance) {
  NoiseOptions o;
  o.sigma = 0.5;
  o.bias = 0.3;
  NoiseModel m(o);
  RandomStream rng(7);
  m.reset(rng);
  const std::size_t n = 20000;
  std::vector<double> e;
  for (std::size_t k = 0; k < n; ++k) e.push_back(m.apply(10.0, 0.1, rng) - 10.0);
  const auto s = stats_of(e);
  EXPECT_NEAR(s.mean, 0.3, 4.0 * 0.5 / std::sqrt(double(n)));           // 4 SE of the mean
  EXPECT_NEAR(s.variance, 0.25, 4.0 * variance_se(0.25, n));             // 4 SE of the variance
}

TEST(NoiseModel, SigmaGrowsWithValue) {
  NoiseOptions o;
  o.sigma = 0.02;
  o.sigma_per_unit = 0.01;  // σ = 0.02 + 0.01·r
  NoiseModel m(o);
  RandomStream rng(8);
  m.reset(rng);
  EXPECT_DOUBLE_EQ(m.white_sigma(50.0, 0.0), 0.52);
  EXPECT_DOUBLE_EQ(m.white_sigma(-50.0, 0.0), 0.52);
  const std::size_t n = 20000;
  for (double r : {1.0, 50.0}) {
    std::vector<double> e;
    for (std::size_t k = 0; k < n; ++k) e.push_back(m.apply(r, 0.1, rng) - r);
    const double sigma = 0.02 + 0.01 * r;
    const auto s = stats_of(e);
    EXPECT_NEAR(s.mean, 0.0, 4.0 * sigma / std::sqrt(double(n)));
    EXPECT_NEAR(s.variance, sigma * sigma, 4.0 * variance_se(sigma * sigma, n)) << "r = " << r;
  }
}

TEST(NoiseModel, NoiseDensityScalesWithRate) {
  NoiseOptions o;
  o.noise_density = 0.01;  // per sample σ = 0.01 / sqrt(0.01 s) = 0.1
  NoiseModel m(o);
  EXPECT_NEAR(m.white_sigma(0.0, 0.01), 0.1, 1e-15);
  EXPECT_NEAR(m.white_sigma(0.0, 0.0001), 1.0, 1e-12);
}

TEST(NoiseModel, GaussMarkovStationaryVarianceAndAutocorrelation) {
  NoiseOptions o;
  o.drift_sigma = 1.0;
  o.drift_tau_s = 2.0;
  NoiseModel m(o);
  RandomStream rng(9);
  m.reset(rng);
  const double dt = 0.1;
  const std::size_t n = 100000;
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = m.apply(0.0, dt, rng);
    EXPECT_EQ(x[k], m.drift());
  }
  const auto s = stats_of(x);
  const double phi = std::exp(-dt / o.drift_tau_s);
  // Stationary variance σ_b²: the samples are correlated, the effective count is n(1−φ)/(1+φ).
  const double n_eff = double(n) * (1.0 - phi) / (1.0 + phi);
  EXPECT_NEAR(s.variance, 1.0, 4.0 * std::sqrt(2.0 / n_eff));
  for (std::size_t lag : {1U, 5U, 10U, 20U}) {
    double c = 0.0;
    for (std::size_t k = 0; k + lag < n; ++k) c += (x[k] - s.mean) * (x[k + lag] - s.mean);
    const double rho = c / double(n - lag) / s.variance;
    const double expected = std::exp(-double(lag) * dt / o.drift_tau_s);
    // Bartlett's formula for the SE of the sample autocorrelation of an AR(1) process.
    const double p2k = std::pow(phi, 2.0 * double(lag));
    const double se =
        std::sqrt(((1.0 + phi * phi) * (1.0 - p2k) / (1.0 - phi * phi) - 2.0 * double(lag) * p2k) / double(n));
    EXPECT_NEAR(rho, expected, 4.0 * se) << "lag " << lag;
  }
}

TEST(NoiseModel, GaussMarkovExactDiscretizationIndependentOfStep) {
  // Stepping 10 × 0.01 s or 1 × 0.1 s gives the same conditional mean e^{-Δt/τ} x and variance.
  NoiseOptions o;
  o.drift_sigma = 1.0;
  o.drift_tau_s = 0.5;
  const std::size_t n = 20000;
  for (int steps : {1, 10}) {
    std::vector<double> x;
    RandomStream rng(10 + std::uint64_t(steps));
    for (std::size_t k = 0; k < n; ++k) {
      NoiseModel m(o);
      m.reset(rng);
      const double x0 = m.drift();
      for (int j = 0; j < steps; ++j) m.advance(0.1 / steps, rng);
      x.push_back(m.drift() - std::exp(-0.1 / 0.5) * x0);
    }
    const double var = 1.0 - std::exp(-2.0 * 0.1 / 0.5);
    const auto s = stats_of(x);
    EXPECT_NEAR(s.mean, 0.0, 4.0 * std::sqrt(var / double(n)));
    EXPECT_NEAR(s.variance, var, 4.0 * variance_se(var, n)) << steps << " steps";
  }
}

TEST(NoiseModel, RandomWalkVarianceGrowsLinearly) {
  NoiseOptions o;
  o.random_walk = 0.2;  // unit/√s
  const double dt = 0.5;
  const std::size_t walks = 10000;
  const std::size_t steps = 40;
  std::vector<std::vector<double>> at(steps);
  RandomStream rng(11);
  for (std::size_t w = 0; w < walks; ++w) {
    NoiseModel m(o);
    m.reset(rng);
    for (std::size_t k = 0; k < steps; ++k) at[k].push_back(m.apply(0.0, dt, rng));
  }
  for (std::size_t k : {0U, 9U, 39U}) {
    const double expected = 0.2 * 0.2 * dt * double(k + 1);  // q²·t
    const auto s = stats_of(at[k]);
    EXPECT_NEAR(s.variance, expected, 4.0 * variance_se(expected, walks)) << "step " << k + 1;
  }
}

TEST(NoiseModel, QuantizationErrorIsUniform) {
  NoiseOptions o;
  o.resolution = 0.1;
  NoiseModel m(o);
  RandomStream values(12);
  RandomStream rng(13);
  m.reset(rng);
  const std::size_t n = 20000;
  const std::size_t bins = 10;
  std::vector<double> e;
  std::vector<std::size_t> histogram(bins, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const double x = values.uniform(-10.0, 10.0);
    const double q = m.apply(x, 0.1, rng);
    EXPECT_NEAR(std::remainder(q, 0.1), 0.0, 1e-9);
    const double err = q - x;
    ASSERT_LE(std::abs(err), 0.05 + 1e-12);
    e.push_back(err);
    const auto b = static_cast<std::size_t>(std::min(double(bins) - 1.0, (err + 0.05) / 0.1 * double(bins)));
    ++histogram[b];
  }
  const auto s = stats_of(e);
  const double var = 0.01 / 12.0;  // uniform over one step: res²/12
  EXPECT_NEAR(s.mean, 0.0, 4.0 * std::sqrt(var / double(n)));
  // Var(e²) of a uniform error = res⁴(1/80 − 1/144).
  EXPECT_NEAR(s.variance, var, 4.0 * std::sqrt(1e-4 * (1.0 / 80.0 - 1.0 / 144.0) / double(n)));
  const double expected = double(n) / double(bins);
  for (std::size_t b = 0; b < bins; ++b) {
    EXPECT_NEAR(double(histogram[b]), expected, 4.0 * std::sqrt(expected * (1.0 - 1.0 / double(bins)))) << "bin " << b;
  }
}

TEST(EpisodeProcess, ActiveFractionIsRateTimesDurationOverOnePlus) {
  // Alternating renewal process, exponential up (mean U = 1/λ) and down (mean D) times:
  // fraction f = D/(U + D) = λD/(1 + λD); over a time T its SE is sqrt(2U²D²/(T(U + D)³)).
  const double rate = 0.01;
  const double duration = 20.0;
  EpisodeProcess p(rate, duration);
  EXPECT_NEAR(p.stationary_fraction(), 0.2 / 1.2, 1e-15);
  RandomStream rng(14);
  const double t_s = 1.0e6;
  std::size_t active = 0;
  const auto n = static_cast<std::size_t>(t_s);
  for (std::size_t k = 0; k < n; ++k) active += p.active(static_cast<TimeNs>(k) * kNsPerSecond, rng) ? 1U : 0U;
  const double f = double(active) / double(n);
  const double u = 1.0 / rate;
  const double se = std::sqrt(2.0 * u * u * duration * duration / (t_s * std::pow(u + duration, 3.0)));
  EXPECT_NEAR(f, p.stationary_fraction(), 4.0 * se);
  // Number of episodes ≈ T / (U + D); Poisson-like SE sqrt of it (generous: 5 SE).
  const double episodes = t_s / (u + duration);
  EXPECT_NEAR(double(p.episodes()), episodes, 5.0 * std::sqrt(episodes));
}

TEST(EpisodeProcess, ZeroRateIsNeverActiveAndBadDurationThrows) {
  EpisodeProcess p(0.0, 1.0);
  RandomStream rng(15);
  for (int k = 0; k < 100; ++k) EXPECT_FALSE(p.active(k * kNsPerSecond, rng));
  EXPECT_THROW(EpisodeProcess(1.0, 0.0), InputError);
  EXPECT_THROW(EpisodeProcess(-1.0, 1.0), InputError);
}

}  // namespace
}  // namespace vtb::errors
