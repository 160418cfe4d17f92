// LocalSubmap: landmarks of the last metres of driving, registered by odometry.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "vtb/core/error.hpp"
#include "vtb/localization/local_submap.hpp"

using namespace vtb;
using namespace vtb::localization;

namespace {

SubmapOptions on(double length_m = 10.0) {
  SubmapOptions o;
  o.length_m = length_m;
  return o;
}

LocalLandmark at(double x, double y, double sigma = 0.1, double diameter = 0.0) {
  LocalLandmark l = LocalLandmark::at(0, x, y, sigma);
  l.diameter = diameter;
  return l;
}

// A world point as the robot at `pose` sees it.
LocalLandmark seen(const Pose2& pose, double wx, double wy, double sigma = 0.1) {
  const Vec2 p = pose.inverse() * Vec2(wx, wy);
  return at(p.x(), p.y(), sigma);
}

}  // namespace

// One landmark seen from two poses is one submap landmark at the mean of its sightings, read in
// the robot frame of the latest pose; its covariance (the latest sighting's) turned into that frame
// and grown by the drift since it was last seen; it is forgotten length_m after that.
TEST(LocalSubmap, RegistersSightingsByOdometryMergesRepeatsAndForgets) {
  SubmapOptions o = on(10.0);
  o.drift_per_m = 0.05;
  LocalSubmap s(o);
  Pose2 robot{0.0, 0.0, 0.0};
  LocalLandmark first = seen(robot, 5.0, 2.0);
  first.diameter = 0.6;
  s.add(std::vector{first, seen(robot, -3.0, 4.0)});
  const Pose2 step{2.0, 0.0, std::numbers::pi / 2};  // 2 m ahead, then a quarter turn left
  s.move(step);
  robot = robot * step;
  LocalLandmark again = seen(robot, 5.1, 2.0);  // 10 cm off: the same rock
  again.cov_xx = 0.04, again.cov_yy = 0.01, again.cov_xy = 0.0;  // robot frame of the new pose
  again.diameter = 0.8;
  s.add(std::vector{again});
  ASSERT_EQ(s.size(), 2U);
  EXPECT_DOUBLE_EQ(s.driven_m(), 2.0);
  {
    const auto lms = s.landmarks();  // the once-seen (-3, 4) is not in the latest map: not read
    ASSERT_EQ(lms.size(), 1U);
    EXPECT_NEAR(lms[0].x, 2.0, 1e-12);  // world (5.05, 2) from (2, 0) facing +y
    EXPECT_NEAR(lms[0].y, -3.05, 1e-12);
    EXPECT_NEAR(lms[0].cov_xx, 0.04, 1e-12);
    EXPECT_NEAR(lms[0].cov_yy, 0.01, 1e-12);
    EXPECT_NEAR(lms[0].cov_xy, 0.0, 1e-12);
    EXPECT_NEAR(lms[0].diameter, 0.7, 1e-12);
  }
  s.move(Pose2{4.0, 0.0, -std::numbers::pi / 2});  // to (2, 4) facing +x: 4 m since last seen
  {
    const auto lms = s.landmarks();
    ASSERT_EQ(lms.size(), 1U);
    EXPECT_NEAR(lms[0].x, 3.05, 1e-12);
    EXPECT_NEAR(lms[0].y, -2.0, 1e-12);
    EXPECT_NEAR(lms[0].cov_xx, 0.01 + 0.2 * 0.2, 1e-12);  // the sighting's axes, turned, + drift^2
    EXPECT_NEAR(lms[0].cov_yy, 0.04 + 0.2 * 0.2, 1e-12);
    EXPECT_NEAR(lms[0].cov_xy, 0.0, 1e-12);
  }
  s.move(Pose2{5.9, 0.0, 0.0});  // 9.9 m since last seen: kept; the once-seen one (11.9 m) is gone
  EXPECT_EQ(s.size(), 1U);
  s.move(Pose2{0.2, 0.0, 0.0});
  EXPECT_EQ(s.size(), 0U);
}

// Read order: the most often seen first, then the most precise; once-seen landmarks only while
// they are in the latest local map (min_sightings); beyond max_landmarks the oldest seen go.
TEST(LocalSubmap, ReadsTheMostOftenSeenFirstAndDropsTheOldest) {
  SubmapOptions o = on(100.0);
  o.max_landmarks = 3;
  LocalSubmap s(o);
  s.add(std::vector{at(1, 0, 0.2), at(2, 0, 0.1)});
  s.move(Pose2{0.1, 0.0, 0.0});
  s.add(std::vector{at(1.9, 0, 0.3), at(5, 0, 0.05), at(6, 0, 0.01)});  // (2, 0) again; two new
  ASSERT_EQ(s.size(), 3U) << "the oldest seen, (1, 0), dropped beyond max_landmarks";
  const auto lms = s.landmarks();
  ASSERT_EQ(lms.size(), 3U);
  EXPECT_NEAR(lms[0].x, 1.9, 1e-12);  // seen twice (odometry frame (2, 0) both times): first
  EXPECT_NEAR(lms[0].cov_xx, 0.09, 1e-12);  // the latest sighting's covariance
  EXPECT_NEAR(lms[1].x, 6.0, 1e-12);  // then the once-seen of the latest map by precision
  EXPECT_NEAR(lms[2].x, 5.0, 1e-12);
}

// Off (length 0) it holds nothing; bad options name their field; non-finite input is ignored.
TEST(LocalSubmap, OffHoldsNothingAndBadOptionsNameTheirField) {
  LocalSubmap off{SubmapOptions{}};
  EXPECT_FALSE(off.enabled());
  off.add(std::vector{at(1, 0)});
  off.move(Pose2{1.0, 0.0, 0.0});
  EXPECT_EQ(off.size(), 0U);
  EXPECT_TRUE(off.landmarks().empty());
  LocalSubmap s(on());
  s.add(std::vector{at(std::nan(""), 0), at(1, 0)});
  s.move(Pose2{std::nan(""), 0.0, 0.0});
  EXPECT_EQ(s.size(), 1U);
  EXPECT_DOUBLE_EQ(s.driven_m(), 0.0);
  for (const auto& [field, bad] : std::vector<std::pair<std::string, SubmapOptions>>{
           {"submap.length_m", [] { SubmapOptions b; b.length_m = -1; return b; }()},
           {"submap.merge_radius_m", [] { SubmapOptions b; b.merge_radius_m = 0; return b; }()},
           {"submap.drift_per_m", [] { SubmapOptions b; b.drift_per_m = std::nan(""); return b; }()},
           {"submap.max_landmarks", [] { SubmapOptions b; b.max_landmarks = 0; return b; }()},
           {"submap.min_sightings", [] { SubmapOptions b; b.min_sightings = 0; return b; }()}}) {
    try {
      LocalSubmap bad_submap(bad);
      ADD_FAILURE() << field << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}
