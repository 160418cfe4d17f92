#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/localization/resampling.hpp"

using namespace vtb::localization;

namespace {

std::vector<double> skewed_weights(std::size_t n) {
  vtb::RandomStream rng(42);
  std::vector<double> w(n);
  for (auto& v : w) v = std::pow(rng.uniform(), 4.0);  // a few heavy particles, many light
  w[3] = 0.0;
  return w;
}

}  // namespace

class ResamplingStatistics : public ::testing::TestWithParam<ResamplingScheme> {};

// Every scheme is unbiased: the mean copy count of particle i is N * w_i. Averaged over 200 runs
// with N = 10 000 the standard error of a count is <= sqrt(N w_i / 200), so 5 standard errors
// (plus one copy for the deterministic schemes' rounding) bound every particle's deviation.
TEST_P(ResamplingStatistics, ExpectedCopyCounts) {
  const std::size_t n = 10000;
  const auto w = skewed_weights(n);
  double total = 0.0;
  for (double v : w) total += v;
  const int runs = 200;
  std::vector<double> copies(n, 0.0);
  vtb::RandomStream rng(1);
  for (int r = 0; r < runs; ++r) {
    const auto idx = resample(w, GetParam(), rng);
    ASSERT_EQ(idx.size(), n);
    ASSERT_TRUE(std::is_sorted(idx.begin(), idx.end()));
    for (auto i : idx) copies[i] += 1.0;
  }
  double max_z = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double expected = static_cast<double>(n) * w[i] / total;
    const double mean = copies[i] / runs;
    const double se = std::sqrt(std::max(expected, 1e-3) / runs);
    max_z = std::max(max_z, std::abs(mean - expected) / se);
    EXPECT_LE(std::abs(mean - expected), 5.0 * se + 0.02) << "particle " << i;
  }
  EXPECT_EQ(copies[3], 0.0);  // zero weight, never drawn
  RecordProperty("max_z", std::to_string(max_z));
}

// The low-variance schemes keep every copy count within one of N w_i.
TEST_P(ResamplingStatistics, DeterministicPartBounds) {
  const std::size_t n = 10000;
  const auto w = skewed_weights(n);
  double total = 0.0;
  for (double v : w) total += v;
  vtb::RandomStream rng(2);
  const auto idx = resample(w, GetParam(), rng);
  std::vector<int> copies(n, 0);
  for (auto i : idx) ++copies[i];
  for (std::size_t i = 0; i < n; ++i) {
    const double expected = static_cast<double>(n) * w[i] / total;
    if (GetParam() == ResamplingScheme::systematic) {
      EXPECT_LE(std::abs(copies[i] - expected), 1.0 + 1e-9);
    } else if (GetParam() == ResamplingScheme::residual) {
      EXPECT_GE(copies[i], static_cast<int>(std::floor(expected + 1e-9)) - 0);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Schemes, ResamplingStatistics,
                         ::testing::Values(ResamplingScheme::systematic, ResamplingScheme::stratified,
                                           ResamplingScheme::residual, ResamplingScheme::multinomial),
                         [](const auto& param_info) { return std::string(to_string(param_info.param)); });

TEST(Resampling, ParsesSchemeNames) {
  for (auto s : {ResamplingScheme::systematic, ResamplingScheme::stratified, ResamplingScheme::residual,
                 ResamplingScheme::multinomial})
    EXPECT_EQ(parse_resampling_scheme(to_string(s)), s);
  try {
    (void)parse_resampling_scheme("sytematic");
    FAIL();
  } catch (const vtb::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("systematic, stratified, residual, multinomial"), std::string::npos);
  }
}

TEST(Resampling, RejectsBadWeights) {
  vtb::RandomStream rng(0);
  const std::vector<double> zero = {0.0, 0.0};
  const std::vector<double> negative = {1.0, -1.0};
  const std::vector<double> nan = {1.0, std::nan("")};
  const std::vector<double> empty;
  EXPECT_THROW((void)resample(zero, ResamplingScheme::systematic, rng), vtb::InputError);
  EXPECT_THROW((void)resample(negative, ResamplingScheme::stratified, rng), vtb::InputError);
  EXPECT_THROW((void)resample(nan, ResamplingScheme::residual, rng), vtb::InputError);
  EXPECT_THROW((void)resample(empty, 3, ResamplingScheme::multinomial, rng), vtb::InputError);
  EXPECT_TRUE(resample(empty, ResamplingScheme::multinomial, rng).empty());
}

TEST(Resampling, DifferentOutputCount) {
  vtb::RandomStream rng(0);
  const std::vector<double> w = {1.0, 3.0};
  for (auto s : {ResamplingScheme::systematic, ResamplingScheme::stratified, ResamplingScheme::residual,
                 ResamplingScheme::multinomial}) {
    const auto idx = resample(w, 1000, s, rng);
    ASSERT_EQ(idx.size(), 1000U);
    const auto ones = std::count(idx.begin(), idx.end(), std::size_t{1});
    EXPECT_NEAR(static_cast<double>(ones), 750.0, 60.0) << to_string(s);
  }
}

TEST(Resampling, EffectiveSampleSize) {
  const std::vector<double> uniform(100, 0.5);
  EXPECT_DOUBLE_EQ(effective_sample_size(uniform), 100.0);
  const std::vector<double> one = {0.0, 0.0, 2.0};
  EXPECT_DOUBLE_EQ(effective_sample_size(one), 1.0);
  const std::vector<double> logs = {-1000.0, -1000.0 + std::log(3.0)};
  EXPECT_NEAR(effective_sample_size_from_log(logs), 16.0 / 10.0, 1e-12);
  const std::vector<double> all_inf = {-std::numeric_limits<double>::infinity()};
  EXPECT_EQ(effective_sample_size_from_log(all_inf), 0.0);
  EXPECT_NEAR(log_sum_exp(logs), -1000.0 + std::log(4.0), 1e-9);
}
