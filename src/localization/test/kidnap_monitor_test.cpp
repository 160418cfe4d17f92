#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "input_error_message.hpp"
#include "vtb/localization/kidnap_monitor.hpp"

using namespace vtb;
using namespace vtb::localization;
using vtb::localization::test::input_error_message;

namespace {

// The short-term average is the latest quality (rate 1), so every low quality is a low update.
KidnapOptions immediate(std::size_t patience) {
  KidnapOptions o;
  o.quality_fast_rate = 1.0;
  o.quality_slow_rate = 0.02;
  o.min_quality = 0.3;
  o.drop = 3.0;
  o.patience = patience;
  return o;
}

}  // namespace

TEST(KidnapMonitor, FiresAfterExactlyPatienceLowUpdatesInARow) {
  KidnapMonitor m(immediate(5));
  for (int k = 0; k < 30; ++k) ASSERT_FALSE(m.observe(2.0, true));  // good updates: never
  for (int k = 0; k < 4; ++k) {
    EXPECT_FALSE(m.observe(0.0, true)) << "low update " << k + 1;
    EXPECT_EQ(m.low_run(), static_cast<std::size_t>(k + 1));
  }
  EXPECT_TRUE(m.observe(0.0, true));  // the 5th
  EXPECT_TRUE(m.observe(0.0, true));  // and it stays kidnapped until reset
  // A good update in between starts the count again.
  m.reset();
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(m.observe(0.0, true));
  EXPECT_FALSE(m.observe(2.0, true));
  EXPECT_EQ(m.low_run(), 0u);
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(m.observe(0.0, true));
  EXPECT_TRUE(m.observe(0.0, true));
}

TEST(KidnapMonitor, ADropBelowTheLongTermAverageIsLow) {
  KidnapOptions o = immediate(3);
  o.min_quality = -100.0;  // only the drop criterion
  KidnapMonitor m(o);
  for (int k = 0; k < 50; ++k) ASSERT_FALSE(m.observe(10.0, true));
  EXPECT_DOUBLE_EQ(m.quality_slow(), 10.0);
  // 2 below the long-term average is within the allowed drop of 3; 4 below is not.
  for (int k = 0; k < 10; ++k) ASSERT_FALSE(m.observe(8.0, true));
  m.reset();
  for (int k = 0; k < 50; ++k) ASSERT_FALSE(m.observe(10.0, true));
  EXPECT_FALSE(m.observe(6.0, true));
  EXPECT_FALSE(m.observe(6.0, true));
  EXPECT_TRUE(m.observe(6.0, true));
}

TEST(KidnapMonitor, OnlyWhileTrackingAndOnlyWhenEnabled) {
  KidnapMonitor m(immediate(2));
  for (int k = 0; k < 10; ++k) EXPECT_FALSE(m.observe(0.0, false));  // global search: never kidnapped
  EXPECT_EQ(m.low_run(), 0u);
  EXPECT_DOUBLE_EQ(m.quality_fast(), 0.0);  // but the averages are kept
  KidnapOptions off = immediate(2);
  off.detection = false;
  KidnapMonitor disabled(off);
  for (int k = 0; k < 10; ++k) EXPECT_FALSE(disabled.observe(0.0, true));
}

TEST(KidnapMonitor, AveragesAreExponentialAndRestartAfterReset) {
  KidnapOptions o;
  o.quality_fast_rate = 0.5;
  o.quality_slow_rate = 0.25;
  KidnapMonitor m(o);
  (void)m.observe(4.0, true);  // the first quality starts both averages
  EXPECT_DOUBLE_EQ(m.quality_fast(), 4.0);
  EXPECT_DOUBLE_EQ(m.quality_slow(), 4.0);
  (void)m.observe(0.0, true);
  EXPECT_DOUBLE_EQ(m.quality_fast(), 2.0);
  EXPECT_DOUBLE_EQ(m.quality_slow(), 3.0);
  // Non-finite qualities are ignored.
  EXPECT_FALSE(m.observe(std::numeric_limits<double>::quiet_NaN(), true));
  EXPECT_DOUBLE_EQ(m.quality_fast(), 2.0);
  m.reset();  // values kept until the next quality, which restarts them
  EXPECT_DOUBLE_EQ(m.quality_fast(), 2.0);
  (void)m.observe(7.0, true);
  EXPECT_DOUBLE_EQ(m.quality_fast(), 7.0);
  EXPECT_DOUBLE_EQ(m.quality_slow(), 7.0);
}

TEST(KidnapMonitor, ValidationNamesTheField) {
  KidnapOptions o;
  o.patience = 0;
  EXPECT_EQ(input_error_message([&] { o.validate(); }), "particle filter option kidnap.patience = 0 (must be > 0)");
  o = KidnapOptions{};
  o.quality_slow_rate = 0.5;  // above the fast rate
  EXPECT_NE(input_error_message([&] { o.validate(); }).find("kidnap.quality_slow_rate"), std::string::npos);
  o = KidnapOptions{};
  o.min_quality = std::numeric_limits<double>::infinity();
  EXPECT_NE(input_error_message([&] { KidnapMonitor{o}; }).find("kidnap.min_quality"), std::string::npos);
  o = KidnapOptions{};
  o.reinit_sigma_xy_m = 0.0;
  EXPECT_NE(input_error_message([&] { o.validate(); }).find("kidnap.reinit_sigma_xy_m"), std::string::npos);
  EXPECT_NO_THROW(KidnapOptions{}.validate());
}
