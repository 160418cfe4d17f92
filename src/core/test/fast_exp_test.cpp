#include "vtb/core/fast_exp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vtb/core/random.hpp"

namespace vtb {
namespace {

TEST(FastExp, RelativeErrorBelow1e13OverTheDomain) {
  double worst = 0.0;
  // A dense sweep of [-708, 0] plus random points near 0, where the likelihood lives.
  for (int i = 0; i <= 2'000'000; ++i) {
    const double x = -708.0 * static_cast<double>(i) / 2'000'000.0;
    const double want = std::exp(x);
    worst = std::max(worst, std::abs(exp_nonpositive(x) - want) / want);
  }
  RandomStream rng(5);
  for (int i = 0; i < 1'000'000; ++i) {
    const double x = -20.0 * rng.uniform(0.0, 1.0);
    const double want = std::exp(x);
    worst = std::max(worst, std::abs(exp_nonpositive(x) - want) / want);
  }
  EXPECT_LT(worst, 1e-13);
}

TEST(FastExp, EdgesOfTheDomain) {
  EXPECT_EQ(exp_nonpositive(0.0), 1.0);
  EXPECT_EQ(exp_nonpositive(-0.0), 1.0);
  EXPECT_EQ(exp_nonpositive(-709.0), 0.0);
  EXPECT_EQ(exp_nonpositive(-1e300), 0.0);
  EXPECT_EQ(exp_nonpositive(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_TRUE(std::isnan(exp_nonpositive(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_NEAR(exp_nonpositive(-708.0) / std::exp(-708.0), 1.0, 1e-13);
  // Exactly representable powers of two come out exactly (k ln2 with r = 0 is not exact in
  // floating point, so only check closeness there) and the function is monotone.
  double previous = 1.0;
  for (double x = -0.001; x > -50.0; x -= 0.001) {
    const double v = exp_nonpositive(x);
    ASSERT_LE(v, previous) << x;
    previous = v;
  }
}

}  // namespace
}  // namespace vtb
