// The stages of localization.visual_gps around the filter: ObservationAdapter (ignore list, class
// map, identities, range correction, range / bearing model, checks), InitPolicy (area of interest,
// the four modes and their priors), JumpMonitor, and the published fix.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "vtb/core/error.hpp"
#include "vtb/localization/init_policy.hpp"
#include "vtb/localization/jump_monitor.hpp"
#include "vtb/localization/observation_adapter.hpp"
#include "vtb/localization/visual_gps_component.hpp"

namespace vtb::localization {
namespace {

LandmarkMap small_map() {
  LandmarkMap m;
  m.add(7, "tree", 0.0, 0.0, 0.0, 0.3, 0.0, 0.1);
  m.add(8, "rock", 10.0, 4.0, 0.0, 1.0, 0.5, 0.4);
  m.add(9, "tree", 2.0, 8.0, 0.0, 0.4, 0.0, 0.2);
  return m;
}

vtb::LandmarkObservation seen(std::string cls, double x, double y, std::int64_t identity = -1) {
  vtb::LandmarkObservation o;
  o.landmark_class = std::move(cls);
  o.x_m = x;
  o.y_m = y;
  o.range_m = std::hypot(x, y);
  o.bearing_rad = std::atan2(y, x);
  o.covariance = {0.04, 0.01, 0.01, 0.09};
  o.diameter_m = 0.3;
  o.identity = identity;
  return o;
}

TEST(ObservationAdapter, IgnoresMapsClassesAndCountsWhatItSkips) {
  ObservationAdapterOptions o;
  o.class_map = "trunk=tree, boulder = rock";
  o.ignore_classes = "robot";
  const ObservationAdapter a(o, small_map());
  LandmarkObservations z;
  z.landmarks = {seen("trunk", 3, 1), seen("robot", 1, 0), seen("boulder", 5, -2), seen("crater", 2, 2),
                 seen("tree", std::nan(""), 1)};
  const auto r = a.convert(z);
  ASSERT_EQ(r.local.size(), 2u);
  EXPECT_EQ(r.local[0].class_id, *a.filter_map().find_class("tree"));
  EXPECT_EQ(r.local[1].class_id, *a.filter_map().find_class("rock"));
  EXPECT_EQ(r.local[0].x, 3.0);
  EXPECT_EQ(r.local[0].cov_xy, 0.01);
  EXPECT_EQ(r.local[0].diameter, 0.3);
  EXPECT_EQ(r.ignored, 1u);
  EXPECT_EQ(r.unknown, 1u);    // crater: not in the map
  EXPECT_EQ(r.nonfinite, 1u);  // NaN position (counted before the class)
  EXPECT_EQ(r.skipped(), 3u);
}

TEST(ObservationAdapter, IdentitiesSelectTheirMapLandmark) {
  ObservationAdapterOptions o;
  o.use_identity = true;
  const ObservationAdapter a(o, small_map());
  EXPECT_EQ(a.filter_map().class_count(), 3u);  // one class per landmark
  LandmarkObservations z;
  z.landmarks = {seen("tube", 1, 1, 8), seen("tube", 1, 1, 42), seen("tube", 1, 1)};
  const auto r = a.convert(z);
  ASSERT_EQ(r.local.size(), 1u);
  EXPECT_EQ(r.local[0].class_id, a.filter_map()[*a.filter_map().find(8)].class_id);
  EXPECT_EQ(r.unknown, 2u);
}

TEST(ObservationAdapter, RangeCorrectionAndRangeBearingModel) {
  ObservationAdapterOptions o;
  o.range_correction_bearing = {0.05, -0.2};
  const ObservationAdapter corrected(o, small_map());
  // At bearing b the factor is 1 / (1 + 0.05 - 0.2 b^2); position and covariance scale with it.
  const auto obs = seen("tree", 4.0, 3.0);
  const double b = std::atan2(3.0, 4.0);
  const double f = 1.0 / (1.0 + 0.05 - 0.2 * b * b);
  EXPECT_DOUBLE_EQ(corrected.range_factor(b), f);
  EXPECT_DOUBLE_EQ(corrected.range_factor(2.0), 1.0 / (1.0 + 0.05 - 0.2));  // clamped to 1 rad
  LandmarkObservations z;
  z.landmarks = {obs};
  const auto r = corrected.convert(z);
  EXPECT_DOUBLE_EQ(r.local[0].x, 4.0 * f);
  EXPECT_DOUBLE_EQ(r.local[0].cov_yy, 0.09 * f * f);
  EXPECT_DOUBLE_EQ(std::atan2(r.local[0].y, r.local[0].x), b) << "the bearing is unchanged";

  o.range_correction_bearing.clear();
  o.sigma_range_m = 0.1;
  o.sigma_range_per_m = 0.02;
  o.sigma_bearing_rad = 0.01;
  const ObservationAdapter modelled(o, small_map());
  const auto m = modelled.convert(z).local.at(0);
  const LocalLandmark expected = LocalLandmark::from_range_bearing(m.class_id, 5.0, b, 0.1 + 0.02 * 5.0, 0.01);
  EXPECT_EQ(m.x, expected.x);
  EXPECT_EQ(m.cov_xx, expected.cov_xx);
  EXPECT_EQ(m.cov_xy, expected.cov_xy);
  EXPECT_EQ(m.diameter, 0.3) << "the measured size is kept";
  // Radial variance (0.2 m)^2, tangential (5 m * 0.01 rad)^2.
  const double radial = m.cov_xx * std::cos(b) * std::cos(b) + 2 * m.cov_xy * std::sin(b) * std::cos(b) +
                        m.cov_yy * std::sin(b) * std::sin(b);
  EXPECT_NEAR(radial, 0.04, 1e-12);
}

TEST(ObservationAdapter, BadOptionsAreInputErrors) {
  ObservationAdapterOptions o;
  o.class_map = "trunk";
  EXPECT_THROW(ObservationAdapter(o, small_map()), InputError);
  o.class_map = "trunk=oak";  // the map has no oak
  try {
    ObservationAdapter a(o, small_map());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.message()).find("which the map does not have"), std::string::npos);
  }
  o.class_map.clear();
  o.range_correction_bearing = {-0.99, 0.0};  // factor 0.01: not > 0.05
  EXPECT_THROW(ObservationAdapter(o, small_map()), InputError);
  o.range_correction_bearing = {0, 0, 0, 0};
  EXPECT_THROW(ObservationAdapter(o, small_map()), InputError);
}

ParticleFilter filter_for(const LandmarkMap& map) {
  ParticleFilterOptions po;
  po.global_particle_count = 2000;
  po.seed = 3;
  return ParticleFilter(map, po);
}

TEST(InitPolicy, AreaIsTheMapBoxWithMarginOrGiven) {
  InitOptions o;
  o.area_margin_m = 2.0;
  const InitPolicy p(o, small_map());
  ASSERT_TRUE(p.area());
  EXPECT_EQ(p.area()->x_min, -2.0);
  EXPECT_EQ(p.area()->x_max, 12.0);
  EXPECT_EQ(p.area()->y_min, -2.0);
  EXPECT_EQ(p.area()->y_max, 10.0);
  // A map without landmarks has no box: no area, and uniform then does not start.
  InitPolicy none(o, LandmarkMap{});
  EXPECT_FALSE(none.area());
  ParticleFilter f = filter_for(LandmarkMap{});
  none.start(f);
  EXPECT_FALSE(none.initialized());
  EXPECT_EQ(f.mode(), FilterMode::uninitialized);
  o.area = {-50, 50, -20, 20};
  EXPECT_EQ(InitPolicy(o, small_map()).area()->x_min, -50.0);
  EXPECT_EQ(InitPolicy(o, LandmarkMap{}).area()->x_min, -50.0);
  o.area = {5, 1, 0, 1};
  EXPECT_THROW(InitPolicy(o, small_map()), InputError);
  LandmarkMap one;
  one.add(1, "tree", 3, 3, 0, 0, 0, 0.1);
  InitOptions no_margin;
  no_margin.area_margin_m = 0.0;
  EXPECT_THROW(InitPolicy(no_margin, one), InputError) << "a single landmark without margin: no area";
}

TEST(InitPolicy, UniformAndPoseStartAtOnceCompassAndGpsWaitForTheirPrior) {
  const LandmarkMap map = small_map();
  {
    InitPolicy p(InitOptions{}, map);
    ParticleFilter f = filter_for(map);
    p.start(f);
    EXPECT_EQ(p.used(), "uniform");
    EXPECT_EQ(f.mode(), FilterMode::global_search);
  }
  {
    InitOptions o;
    o.mode = InitMode::kPose;
    o.initial_pose = {5.0, 4.0, 0.5};
    o.prior_sigma_xy_m = 0.5;
    InitPolicy p(o, map);
    ParticleFilter f = filter_for(map);
    p.start(f);
    EXPECT_EQ(p.used(), "pose");
    EXPECT_NEAR(f.estimate().pose.x, 5.0, 0.05);
    EXPECT_NEAR(std::sqrt(f.estimate().covariance(0, 0)), 0.5, 0.05);
    EXPECT_NEAR(std::sqrt(f.estimate().covariance(2, 2)), 0.1, 0.01) << "default heading sigma 0.1 rad";
    o.initial_pose = {1.0, 2.0};
    EXPECT_THROW(InitPolicy(o, map), InputError);
  }
  {
    InitOptions o;
    o.mode = InitMode::kCompass;
    InitPolicy p(o, map);
    ParticleFilter f = filter_for(map);
    p.start(f);
    EXPECT_FALSE(p.initialized());
    EXPECT_FALSE(p.try_initialize(f, nullptr, nullptr));
    const CompassHeading c{1.0, 0.04 * 0.04};
    EXPECT_TRUE(p.try_initialize(f, nullptr, &c));
    EXPECT_EQ(p.used(), "uniform+compass");
    double worst = 0.0;  // every heading within 3 sigma (0.12 rad) of the compass
    for (double th : f.particles().theta) worst = std::max(worst, std::abs(wrap_angle(th - 1.0)));
    EXPECT_LE(worst, 0.12 + 1e-12);
    EXPECT_GT(worst, 0.11);
  }
  {
    InitOptions o;
    o.mode = InitMode::kGps;
    InitPolicy p(o, map);
    ParticleFilter f = filter_for(map);
    GpsFix g;
    EXPECT_FALSE(p.try_initialize(f, &g, nullptr)) << "no fix yet";
    g.status = GpsFix::Status::kFix;
    g.position = {4.0, 5.0, 0.0};
    g.covariance = {4.0, 0, 0, 0, 4.0, 0, 0, 0, 9.0};
    EXPECT_TRUE(p.try_initialize(f, &g, nullptr));
    EXPECT_EQ(p.used(), "gps");
    EXPECT_NEAR(std::sqrt(f.estimate().covariance(0, 0)), 2.0, 0.1) << "sigma from the fix's covariance";
    EXPECT_GT(std::sqrt(f.estimate().covariance(2, 2)), 1.5) << "heading unknown without a compass";
  }
}

TEST(JumpMonitor, EstimatesFarFromGpsOrCompassAreJumps) {
  JumpMonitor m(JumpOptions{3.0});
  PoseEstimate e;
  e.mode = FilterMode::tracking;
  e.pose = Pose2{10.0, 0.0, 0.0};
  e.covariance = Mat3::Identity() * 0.01;
  GpsFix g;
  g.status = GpsFix::Status::kFix;
  g.position = {10.5, 0.0, 0.0};
  g.covariance = {0.25, 0, 0, 0, 0.25, 0, 0, 0, 1};
  m.check(e, &g, nullptr);  // 0.5 m, sigma sqrt(0.26): 1 sigma
  EXPECT_EQ(m.checks(), 1u);
  EXPECT_EQ(m.jumps(), 0u);
  g.position = {12.0, 0.0, 0.0};  // 3.9 sigma
  m.check(e, &g, nullptr);
  EXPECT_EQ(m.jumps(), 1u);
  const CompassHeading c{0.5, 0.0025};  // 0.5 rad off, sigma sqrt(0.0125): 4.5 sigma
  m.check(e, nullptr, &c);
  EXPECT_EQ(m.jumps(), 2u);
  e.mode = FilterMode::global_search;
  m.check(e, &g, &c);
  EXPECT_EQ(m.checks(), 3u) << "only tracking estimates are checked";
  EXPECT_THROW(JumpMonitor(JumpOptions{0.0}), InputError);
}

// A fix for a confident estimate (tracking, or converged with require_evidence), else a no-fix.
TEST(VisualGpsFix, TrackingEstimateWithTheMapErrorAddedAndNoFixOtherwise) {
  PoseEstimate e;
  e.mode = FilterMode::tracking;
  e.confident = true;
  e.pose = Pose2{1.0, 2.0, 0.3};
  e.covariance << 0.01, 0.002, 0.0, 0.002, 0.02, 0.0, 0.0, 0.0, 0.001;
  const GpsFix f = fix_from_estimate(e, 0.05);
  EXPECT_EQ(f.status, GpsFix::Status::kEstimate);
  EXPECT_EQ(f.position[0], 1.0);
  EXPECT_DOUBLE_EQ(f.covariance[0], 0.06);
  EXPECT_DOUBLE_EQ(f.covariance[4], 0.07);
  EXPECT_EQ(f.covariance[1], 0.002);
  EXPECT_EQ(f.heading_rad, 0.3);
  EXPECT_TRUE(f.has_heading);
  e.confident = false;  // e.g. tracking but not converged, with require_evidence
  EXPECT_EQ(fix_from_estimate(e, 0.0).status, GpsFix::Status::kNoFix);
  e.pose.x = std::numeric_limits<double>::quiet_NaN();
  e.confident = true;
  const GpsFix bad = fix_from_estimate(e, 0.0);
  EXPECT_EQ(bad.status, GpsFix::Status::kNoFix);
  EXPECT_EQ(bad.covariance[0], 1e6);
}

}  // namespace
}  // namespace vtb::localization
