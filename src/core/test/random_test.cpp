#include "vtb/core/random.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace vtb {
namespace {

TEST(RandomStream, SameSeedSameSequence) {
  RandomStream a(42);
  RandomStream b(42);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a(), b());
}

TEST(RandomStream, DifferentSeedsDiffer) {
  RandomStream a(1);
  RandomStream b(2);
  int equal = 0;
  for (int i = 0; i < 1000; ++i) equal += a() == b() ? 1 : 0;
  EXPECT_EQ(equal, 0);
}

TEST(RandomStream, DerivedSeedsDependOnNameAndSeed) {
  EXPECT_EQ(derive_seed(7, "laser"), derive_seed(7, "laser"));
  EXPECT_NE(derive_seed(7, "laser"), derive_seed(7, "lasers"));
  EXPECT_NE(derive_seed(7, "laser"), derive_seed(8, "laser"));
}

TEST(RandomStream, KnownFirstValuesArePlatformIndependent) {
  // Pinned so that a change of generator or seeding (which would silently change every recorded
  // experiment) shows up as a failing test.
  RandomStream r(0);
  EXPECT_EQ(r(), 11091344671253066420ULL);
  RandomStream g(42);
  EXPECT_DOUBLE_EQ(g.normal(), -0.72621913824478568);
  EXPECT_EQ(stable_hash(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(stable_hash("a"), 0xaf63dc4c8601ec8cULL);
}

TEST(RandomStream, UniformMomentsN100k) {
  RandomStream r(123);
  const int n = 100000;
  double sum = 0.0;
  double sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  // Standard error of the mean is sqrt(1/12/n) = 0.0009; 5 sigma tolerance.
  EXPECT_NEAR(mean, 0.5, 0.0046);
  EXPECT_NEAR(var, 1.0 / 12.0, 0.002);
}

TEST(RandomStream, NormalMomentsN100k) {
  RandomStream r(99);
  const int n = 100000;
  double sum = 0.0;
  double sum2 = 0.0;
  double sum4 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal(2.0, 3.0);
    sum += x;
    sum2 += (x - 2.0) * (x - 2.0);
    sum4 += std::pow((x - 2.0) / 3.0, 4);
  }
  // SE(mean) = 3/sqrt(n) = 0.0095; SE(var) = 9*sqrt(2/n) = 0.04; kurtosis 3 with SE ~ 0.025.
  EXPECT_NEAR(sum / n, 2.0, 0.05);
  EXPECT_NEAR(sum2 / n, 9.0, 0.2);
  EXPECT_NEAR(sum4 / n, 3.0, 0.12);
}

TEST(RandomStream, UniformIndexIsUnbiased) {
  RandomStream r(5);
  std::vector<int> counts(7, 0);
  const int n = 70000;
  for (int i = 0; i < n; ++i) ++counts[r.uniform_index(7)];
  for (int c : counts) EXPECT_NEAR(c, n / 7, 5 * std::sqrt(n / 7.0));
}

TEST(RandomStream, PoissonMean) {
  RandomStream r(17);
  for (double mean : {0.5, 4.0, 80.0}) {
    double sum = 0.0;
    const int n = 20000;
    for (int i = 0; i < n; ++i) sum += static_cast<double>(r.poisson(mean));
    EXPECT_NEAR(sum / n, mean, 5 * std::sqrt(mean / n)) << "mean " << mean;
  }
}

TEST(RandomStream, ForkIsIndependentOfParentState) {
  RandomStream parent(11);
  RandomStream child1 = parent.fork("noise");
  parent();
  parent();
  RandomStream child2 = parent.fork("noise");
  EXPECT_EQ(child1(), child2());
}

}  // namespace
}  // namespace vtb
