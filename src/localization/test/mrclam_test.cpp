// A shortened MRCLAM evaluation (robot 1, first 300 s) when the dataset is present.
#include <gtest/gtest.h>

#include <cstdio>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "vtb/localization/ambiguity_monitor.hpp"
#include "vtb/localization/landmark_map.hpp"

#include "mrclam.hpp"

using namespace vtb;
using namespace vtb::localization;

TEST(Mrclam, Robot1First300Seconds) {
  const auto dir = mrclam::default_directory();
  if (!std::filesystem::exists(dir / "Robot1_Odometry.dat")) GTEST_SKIP() << "MRCLAM data not found at " << dir;
  const auto data = mrclam::load(dir);
  auto options = mrclam::tuned_options();
  options.duration_s = 300.0;
  for (auto identities : {mrclam::Identities::known, mrclam::Identities::hidden}) {
    const auto r = mrclam::evaluate(data, 1, identities, options);
    ASSERT_TRUE(r.converged) << mrclam::to_string(identities);
    EXPECT_LT(r.convergence_time_s, 60.0) << mrclam::to_string(identities);
    // Regression guards, not the evaluation targets (see mrclam_eval): the first 300 s contain
    // an 80 s pause of sightings. Measured (seed 1): known RMSE 0.190 m, median 0.090 m, final error 0.04 m.
    // Hidden: the first convergence (20 s) is on the mirror image of the nearly point-symmetric
    // layout; the tracked alternative (AmbiguityOptions::shadow_particles) moves the filter to the
    // true pose at ~190 s, so only the final error is guarded there (measured 0.03 m).
    if (identities == mrclam::Identities::known) {
      EXPECT_LT(r.rmse_m, 0.22);
      EXPECT_LT(r.median_m, 0.11);
    } else {
      EXPECT_GE(r.summary.mode_switches, 1u);
    }
    EXPECT_LT(r.final_error_m, 0.25) << mrclam::to_string(identities);
    RecordProperty(std::string("rmse_") + mrclam::to_string(identities), std::to_string(r.rmse_m));
    RecordProperty(std::string("final_error_") + mrclam::to_string(identities), std::to_string(r.final_error_m));
    std::printf("%s: RMSE %.3f m, median %.3f m, final error %.3f m, converged at %.1f s, mode switches %zu\n",
                mrclam::to_string(identities), r.rmse_m, r.median_m, r.final_error_m, r.convergence_time_s,
                r.summary.mode_switches);
  }
}

// The arena's layout, identities hidden (all tubes one class), is nearly point-symmetric: its
// self-similarities include the half turn, and none is nearly the identity (a transform that
// lands at least half of the tubes on themselves and one or two on a close neighbour would put a
// "rival" on the estimate itself; the old identity test let one through here).
TEST(Mrclam, SelfSimilaritiesOfTheHiddenLayoutAreNeverNearlyTheIdentity) {
  const auto dir = mrclam::default_directory();
  if (!std::filesystem::exists(dir / "Landmark_Groundtruth.dat")) GTEST_SKIP() << "MRCLAM data not found at " << dir;
  const auto data = mrclam::load(dir);
  LandmarkMap map;
  map.intern_class("tube");
  std::uint32_t id = 1;
  for (const auto& l : data.landmarks) map.add(Landmark{id++, 0, l.x, l.y, 0.0, 0.0, 0.0, 0.02});
  const AmbiguityOptions options;  // the defaults, as scenarios/mrclam-anonymous.yaml uses them
  const auto found = find_self_similarities(map, options);
  ASSERT_FALSE(found.empty());
  bool half_turn = false;
  for (const Pose2& t : found) {
    std::size_t onto_itself = 0;
    for (const auto& l : data.landmarks) {
      const Vec2 p = t * Vec2(l.x, l.y);
      if (std::hypot(p.x() - l.x, p.y() - l.y) < options.match_tolerance_m) ++onto_itself;
    }
    EXPECT_LT(2 * onto_itself, data.landmarks.size()) << "transform " << t.x << " " << t.y << " " << t.theta;
    half_turn = half_turn || std::abs(std::abs(wrap_angle(t.theta)) - std::numbers::pi) < 0.2;
  }
  EXPECT_TRUE(half_turn);
}
