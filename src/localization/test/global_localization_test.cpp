// Global localization on a stand too large for uniform particles: the candidate search, the
// evidence state (searching / ambiguous / converged) and "never confidently wrong".

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/candidate_search.hpp"
#include "vtb/localization/particle_filter.hpp"
#include "synthetic_stand.hpp"

using namespace vtb;
using namespace vtb::localization;
using vtb::localization::synthetic::SparseRocks;
using vtb::localization::synthetic::Stand;

namespace {

ParticleFilterOptions options(bool candidates) {
  ParticleFilterOptions o;
  o.global_particle_count = 20000;
  o.tracking_particle_count = 1000;
  o.seed = 11;
  o.likelihood.clutter_density_per_m2 = 1.0 / 700.0;  // about one over the sensed area
  o.candidates.enabled = candidates;
  o.evidence.require_evidence = true;
  return o;
}

double distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace

// The true pose is among the candidates, first, to within the map's error, whatever the heading;
// the same candidates with one and two threads and on a second call.
TEST(CandidateSearch, FindsTheTruePoseFirstWithoutAHeadingPrior) {
  const Stand stand(200.0);
  CandidateSearchOptions co;
  co.enabled = true;
  CandidateSearch search(stand.map, co);
  EXPECT_GT(search.pair_count(), stand.map.size());
  const LandmarkLikelihood likelihood(stand.map, options(true).likelihood);
  RandomStream rng(5);
  int first = 0;
  for (const Pose2 truth : {Pose2{60.0, 70.0, 2.0}, Pose2{150.0, 40.0, -1.0}, Pose2{100.0, 160.0, 0.2}}) {
    const auto z = likelihood.prepare(stand.observe(truth, rng));
    ASSERT_GT(z.size(), 50U);
    std::vector<PoseCandidate> one, two;
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
      one = search.search(z, likelihood, SearchWindow{});
    }
    {
      tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
      two = search.search(z, likelihood, SearchWindow{});
    }
    ASSERT_FALSE(one.empty());
    ASSERT_EQ(one.size(), two.size());
    for (std::size_t k = 0; k < one.size(); ++k) {
      EXPECT_EQ(one[k].pose, two[k].pose);
      EXPECT_EQ(one[k].log_likelihood, two[k].log_likelihood);
    }
    EXPECT_GT(search.last_stats().hypotheses, search.last_stats().verified);
    // Stated tolerance: 0.3 m map error -> within 0.3 m and 0.02 rad.
    if (distance(one[0].pose, truth) < 0.3 && std::abs(wrap_angle(one[0].pose.theta - truth.theta)) < 0.02) ++first;
    // The true pose's matches fit their covariances; the runner-up's are chance neighbours.
    EXPECT_LT(one[0].mean_nis, 2.5);
    if (one.size() > 1) {
      EXPECT_GT(one[0].log_likelihood - one[1].log_likelihood, 20.0);
    }
  }
  EXPECT_EQ(first, 3);
}

// A heading window that excludes the truth finds nothing at the true position; a position
// window elsewhere finds nothing there either.
TEST(CandidateSearch, WindowsBoundWhereCandidatesLie) {
  const Stand stand(120.0);
  CandidateSearchOptions co;
  co.enabled = true;
  CandidateSearch search(stand.map, co);
  const LandmarkLikelihood likelihood(stand.map, options(true).likelihood);
  RandomStream rng(6);
  const Pose2 truth{50.0, 60.0, 0.5};
  const auto z = likelihood.prepare(stand.observe(truth, rng));
  const auto right = search.search(z, likelihood, SearchWindow{0, 120, 0, 120, 0.5, 0.3});
  ASSERT_FALSE(right.empty());
  EXPECT_LT(distance(right[0].pose, truth), 0.3);
  for (const auto& c : right) EXPECT_LE(std::abs(wrap_angle(c.pose.theta - 0.5)), 0.3 + 0.05);
  for (const auto& c : search.search(z, likelihood, SearchWindow{0, 120, 0, 120, 0.5 + std::numbers::pi, 0.3}))
    EXPECT_GT(distance(c.pose, truth), 1.0);
  for (const auto& c : search.search(z, likelihood, SearchWindow{80, 120, 0, 40, 0.0, std::numbers::pi})) {
    EXPECT_GE(c.pose.x, 80.0);
    EXPECT_LE(c.pose.y, 40.0);
  }
}

// Maps and local maps too small for a pair: no candidates, no exception, no NaN; disabled: none.
TEST(CandidateSearch, DegenerateInputGivesNoCandidates) {
  CandidateSearchOptions co;
  co.enabled = true;
  for (int n : {1, 2}) {
    LandmarkMap map;
    map.intern_class("tree");
    for (int i = 0; i < n; ++i) map.add(Landmark{static_cast<std::uint32_t>(i + 1), 0, 5.0 * i, 0.0, 0.0, 0.3, 0.0, 0.3});
    CandidateSearch search(map, co);
    const LandmarkLikelihood likelihood(map, LikelihoodOptions{});
    for (std::size_t m : {0U, 1U, 2U}) {
      LocalLandmarkMap local;
      for (std::size_t i = 0; i < m; ++i) local.push_back(LocalLandmark::at(0, 2.0 + 5.0 * static_cast<double>(i), 1.0, 0.1));
      for (const auto& c : search.search(likelihood.prepare(local), likelihood, SearchWindow{})) {
        EXPECT_TRUE(std::isfinite(c.pose.x) && std::isfinite(c.pose.y) && std::isfinite(c.pose.theta));
        EXPECT_TRUE(std::isfinite(c.log_likelihood));
      }
    }
  }
  const Stand stand(40.0);
  co.enabled = false;
  CandidateSearch off(stand.map, co);
  EXPECT_EQ(off.pair_count(), 0U);
  const LandmarkLikelihood likelihood(stand.map, LikelihoodOptions{});
  RandomStream rng(1);
  EXPECT_TRUE(off.search(likelihood.prepare(stand.observe(Pose2{20, 20, 0}, rng)), likelihood, SearchWindow{}).empty());
  co.pair_max_m = co.pair_min_m;
  EXPECT_THROW(CandidateSearch(stand.map, co), vtb::InputError);
}

// A 250 m stand, 20 000 particles (one per 3 m^2), heading known to +-0.3 rad: with candidates
// the filter is converged within 0.3 m after a few local maps; with or without them, whenever it
// says converged (its fix) it is right (< 1 m): never confidently wrong.
TEST(ParticleFilter, CandidateSearchFindsALargeStandAndTheStateIsNeverConfidentlyWrong) {
  const Stand stand(250.0);
  for (const bool candidates : {true, false}) {
    ParticleFilter f(stand.map, options(candidates));
    Pose2 truth{120.0, 90.0, 0.7};
    f.initialize_uniform(AreaOfInterest{0, 250, 0, 250, 0.4, 1.0});
    RandomStream rng(21);
    int converged_at = -1, confident_wrong = 0;
    for (int k = 0; k < 25; ++k) {
      const Pose2 step{0.5, 0.0, 0.02};
      truth = truth * step;
      f.predict(step, 0.5);
      (void)f.update(stand.observe(truth, rng));
      const auto e = f.estimate();
      EXPECT_EQ(e.confident, f.state() == LocalizationState::converged);
      if (e.confident && distance(e.pose, truth) > 1.0) ++confident_wrong;
      if (e.confident && converged_at < 0) converged_at = k;
    }
    EXPECT_EQ(confident_wrong, 0) << "candidates " << candidates << ": " << f.summary().brief();
    if (candidates) {
      ASSERT_GE(converged_at, 0) << f.summary().brief();
      EXPECT_LE(converged_at, 5);
      EXPECT_LT(distance(f.estimate().pose, truth), 0.3) << f.summary().brief();
      EXPECT_EQ(f.state(), LocalizationState::converged);
      ASSERT_FALSE(f.modes().empty());
      EXPECT_DOUBLE_EQ(f.modes()[0].mass, 1.0);
    }
  }
}


// The sparse scene, no heading prior, the fix only when converged, 30 m of driving. Judged on the
// latest local map alone, the evidence is fooled where a third of the map rocks are detectable
// (confident fixes 100 m off); judged on a 15 m submap (the estimate against the best other place
// on it) it never is. Where 40 % are detectable, the submap filter finds the place (within 1 m).
TEST(ParticleFilter, ASubmapKeepsASparseSceneFromFoolingTheEvidence) {
  for (const double seen_share : {0.3, 0.4}) {
    const SparseRocks scene(200.0, seen_share);
    for (const double submap_m : {0.0, 15.0}) {
      ParticleFilterOptions o;
      o.global_particle_count = 20000;
      o.tracking_particle_count = 1000;
      o.seed = 5;
      o.candidates.enabled = true;
      o.candidates.query_pairs = 12;
      o.candidates.submap.length_m = submap_m;
      o.evidence.require_evidence = true;
      o.evidence.lost_after = 20;
      ParticleFilter f(scene.map, o);
      Pose2 truth{80.0, 110.0, 2.5};
      f.initialize_uniform(AreaOfInterest{0, scene.extent, 0, scene.extent, -std::numbers::pi, std::numbers::pi});
      RandomStream rng(3);
      int fixed_at = -1, confident_wrong = 0;
      for (int k = 0; k < 60; ++k) {  // a local map every 0.5 m
        const Pose2 step{0.5, 0.0, 0.01};
        truth = truth * step;
        f.predict(step, 1.0);
        (void)f.update(scene.observe(truth, rng));
        const auto e = f.estimate();
        if (e.confident && distance(e.pose, truth) > 5.0) ++confident_wrong;
        if (e.confident && distance(e.pose, truth) <= 1.0 && fixed_at < 0) fixed_at = k;
        if (submap_m > 0.0 && f.state() == LocalizationState::converged) {
          EXPECT_GE(f.summary().rival_evidence, o.evidence.min_log_ratio);
        }
      }
      const std::string what = fmt::format("seen {}, submap {} m: {}", seen_share, submap_m, f.summary().brief());
      std::printf("%s; first correct fix at local map %d, %d confident and wrong\n", what.c_str(), fixed_at, confident_wrong);
      if (submap_m > 0.0) {
        EXPECT_EQ(confident_wrong, 0) << what;
        EXPECT_GT(f.submap().size(), 20U) << what;
        if (seen_share >= 0.4) {
          EXPECT_GE(fixed_at, 0) << what;
        }
      } else if (seen_share < 0.4) {
        EXPECT_GT(confident_wrong, 0) << "the local map alone is no longer fooled: " << what;
      }
    }
  }
}

// Converged, then nothing seen for a while: after evidence.window empty local maps the state is
// no longer converged (no fix from dead reckoning alone), the filter keeps tracking (not lost);
// with sightings again it is converged again.
TEST(ParticleFilter, NothingSeenForAWhileIsNoLongerConverged) {
  const Stand stand(100.0);
  auto o = options(false);
  o.evidence.lost_after = 3;
  ParticleFilter f(stand.map, o);
  Pose2 truth{50.0, 50.0, 0.3};
  f.initialize_around(PosePrior{truth, 0.05, 0.005});
  RandomStream rng(4);
  const Pose2 step{0.5, 0.0, 0.0};
  const auto drive = [&](bool see) {
    truth = truth * step;
    f.predict(step, 0.5);
    (void)f.update(see ? stand.observe(truth, rng) : LocalLandmarkMap{});
  };
  for (int k = 0; k < 15; ++k) drive(true);
  ASSERT_EQ(f.state(), LocalizationState::converged) << f.summary().brief();
  for (std::size_t k = 0; k + 1 < o.evidence.window; ++k) {
    drive(false);
    EXPECT_EQ(f.state(), LocalizationState::converged) << "after " << k + 1 << " empty local maps";
  }
  for (int k = 0; k < 30; ++k) {
    drive(false);
    EXPECT_EQ(f.state(), LocalizationState::searching);
    EXPECT_FALSE(f.estimate().confident);
    EXPECT_EQ(f.mode(), FilterMode::tracking);
  }
  EXPECT_EQ(f.summary().lost, 0U);
  for (int k = 0; k < 10; ++k) drive(true);
  EXPECT_EQ(f.state(), LocalizationState::converged) << f.summary().brief();
  EXPECT_LT(distance(f.estimate().pose, truth), 0.5);
}

// Tracking a wrong place (a tight prior 25 m off): the matches are chance neighbours, the state
// never says converged there and no fix is given; with lost_after the filter searches again
// (around the prior it was given: the truth is outside, so it stays searching). Around the truth it is
// converged from the first tracking update on (the global search takes min_global_iterations).
TEST(ParticleFilter, ATrackedWrongPlaceIsNotConverged) {
  const Stand stand(150.0);
  for (const double offset : {0.0, 25.0}) {
    auto o = options(true);
    o.evidence.lost_after = 5;
    ParticleFilter f(stand.map, o);
    Pose2 truth{70.0, 70.0, 0.0};
    f.initialize_around(PosePrior{Pose2{truth.x + offset, truth.y, 0.0}, 0.05, 0.005});
    RandomStream rng(8);
    int converged = 0, confident_wrong = 0;
    for (int k = 0; k < 16; ++k) {
      const Pose2 step{0.5, 0.0, 0.0};
      truth = truth * step;
      f.predict(step, 0.5);
      (void)f.update(stand.observe(truth, rng));
      if (f.state() == LocalizationState::converged) ++converged;
      if (f.estimate().confident && distance(f.estimate().pose, truth) > 1.0) ++confident_wrong;
    }
    EXPECT_EQ(confident_wrong, 0) << f.summary().brief();
    if (offset == 0.0) {
      EXPECT_EQ(converged, 16 - static_cast<int>(o.min_global_iterations) + 1) << f.summary().brief();
      EXPECT_EQ(f.summary().lost, 0U);
    } else {
      EXPECT_EQ(converged, 0) << f.summary().brief();
      EXPECT_GE(f.summary().lost, 1U) << f.summary().brief();
    }
  }
}

// A point-symmetric map (hidden identities): the estimate's mirror image is its rival, so the
// state is ambiguous, never converged, however long the robot looks; one landmark off the
// symmetry, in view, lets the evidence pick the true pose (converged, and right, while two or more
// landmarks are in view).
TEST(ParticleFilter, ASymmetricMapStaysAmbiguousUntilTheSightingsTellTheMirrorApart) {
  for (const bool off_symmetry : {false, true}) {
    std::vector<std::pair<double, double>> pts = {{1, 1}, {9, 5}, {2, 5}, {8, 1}, {4, 0}, {6, 6}};
    if (off_symmetry) pts.emplace_back(5, 2.5);
    LandmarkMap map;
    map.intern_class("tube");
    std::uint32_t id = 1;
    for (auto [x, y] : pts) map.add(Landmark{id++, 0, x, y, 0.0, 0.0, 0.0, 0.02});
    ParticleFilterOptions o;
    o.global_particle_count = 2000;
    o.tracking_particle_count = 500;
    o.seed = 4;
    o.ambiguity.check = true;
    o.kidnap.detection = false;
    o.evidence.require_evidence = true;
    ParticleFilter f(map, o);
    ASSERT_FALSE(f.ambiguity_monitor().self_similarities().empty());
    Pose2 truth{3.0, 3.0, 0.0};
    f.initialize_around(PosePrior{truth, 0.05, 0.02});
    RandomStream rng(8);
    int converged = 0, ambiguous = 0, confident_wrong = 0;
    LocalizationState state_seeing_two = LocalizationState::searching;  // at the last local map of 2+ landmarks
    for (int k = 0; k < 40; ++k) {  // turning on the spot, a local map every 0.5 s
      for (int s = 0; s < 5; ++s) {
        truth = truth * Pose2{0.0, 0.0, 0.02};
        f.predict(0.0, 0.2, 0.1);
      }
      LocalLandmarkMap local;
      const Pose2 inv = truth.inverse();
      for (auto [x, y] : pts) {
        const Vec2 p = inv * Vec2(x, y);
        const double b = std::atan2(p.y(), p.x());
        if (std::abs(b) > 1.0) continue;
        local.push_back(LocalLandmark::from_range_bearing(0, p.norm() + 0.05 * rng.normal(), b + 0.01 * rng.normal(), 0.05, 0.01));
      }
      if (local.empty()) continue;
      (void)f.update(local);
      converged += f.state() == LocalizationState::converged;
      ambiguous += f.state() == LocalizationState::ambiguous;
      if (local.size() >= 2) state_seeing_two = f.state();
      if (f.estimate().confident && distance(f.estimate().pose, truth) > 0.5) ++confident_wrong;
    }
    EXPECT_EQ(confident_wrong, 0) << f.summary().brief();
    if (!off_symmetry) {
      EXPECT_EQ(converged, 0) << f.summary().brief();
      EXPECT_GT(ambiguous, 20) << f.summary().brief();
      ASSERT_EQ(f.modes().size(), 2U);  // the estimate and its mirror image
    } else {
      // (After evidence.window local maps of one landmark each the state is ambiguous again: a
      // turn about it fits as well.)
      EXPECT_EQ(state_seeing_two, LocalizationState::converged) << f.summary().brief();
      EXPECT_GT(converged, 10);
      EXPECT_GT(f.summary().rival_evidence, o.evidence.min_log_ratio);
    }
  }
}

// --- Bad input: maps that cannot single out a place, a robot outside the map -----------------------

// The pose information of matched sightings: one landmark leaves a turn about it free, however
// often and from wherever it is seen (the views moved to one pose); two landmarks pin the pose
// down, also one seen from each of two poses.
TEST(PoseInformation, OneLandmarkNeverPinsThePoseDownTwoDo) {
  LandmarkMap map;
  map.intern_class("tree");
  map.add(Landmark{1, 0, 10.0, 10.0, 0.0, 0.0, 0.0, 0.1});
  map.add(Landmark{2, 0, 14.0, 10.0, 0.0, 0.0, 0.0, 0.1});
  const LandmarkLikelihood model(map, LikelihoodOptions{});
  const auto sees = [&](const Pose2& pose, std::initializer_list<int> which) {
    LocalLandmarkMap local;
    for (int k : which) {
      const Vec2 p = pose.inverse() * Vec2(map.landmarks()[k].x, map.landmarks()[k].y);
      local.push_back(LocalLandmark::from_range_bearing(0, p.norm(), std::atan2(p.y(), p.x()), 0.03, 0.003));
    }
    return model.consistency(model.prepare(local), pose.x, pose.y, pose.theta);
  };
  const Pose2 a{5.0, 5.0, 0.3}, b = a * Pose2{3.0, 0.0, 0.4};
  const auto one_a = sees(a, {0}), one_b = sees(b, {0}), two_a = sees(a, {0, 1}), other_b = sees(b, {1});
  EXPECT_EQ(one_a.matched, 1U);
  EXPECT_EQ(two_a.matched, 2U);
  EXPECT_FALSE(std::isfinite(one_a.information.sigmas().heading_rad));
  PoseInformation same = one_a.information.moved(a, b);
  same += one_b.information;
  EXPECT_GT(same.sigmas().heading_rad, 10.0) << "one landmark from two places";
  // Two landmarks: the information is sum H^T S^-1 H with H the observations' derivative by the
  // pose, here by central differences (tolerance 1e-6 relative).
  {
    const auto observe = [&](const Pose2& p, int k) {
      return p.inverse() * Vec2(map.landmarks()[k].x, map.landmarks()[k].y);
    };
    LocalLandmarkMap local;
    for (int k : {0, 1}) {
      const Vec2 p = observe(a, k);
      local.push_back(LocalLandmark::from_range_bearing(0, p.norm(), std::atan2(p.y(), p.x()), 0.03, 0.003));
    }
    const PreparedObservations z = model.prepare(local);
    std::array<std::array<double, 3>, 3> expected{};
    for (int k : {0, 1}) {
      const auto& o = z.items[k];
      const double sa = o.a + 0.01, sb = o.b, sc = o.c + 0.01, det = sa * sc - sb * sb;
      std::array<Vec2, 3> h;
      for (int j = 0; j < 3; ++j) {
        std::array<double, 3> d{0.0, 0.0, 0.0};
        d[j] = 1e-6;
        h[j] = (observe(Pose2{a.x + d[0], a.y + d[1], a.theta + d[2]}, k) -
                observe(Pose2{a.x - d[0], a.y - d[1], a.theta - d[2]}, k)) / 2e-6;
      }
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          expected[i][j] += (h[i].x() * (sc * h[j].x() - sb * h[j].y()) + h[i].y() * (-sb * h[j].x() + sa * h[j].y())) / det;
    }
    const PoseInformation& got = two_a.information;
    const std::array<double, 6> g{got.xx, got.xy, got.xt, got.yy, got.yt, got.tt};
    const std::array<double, 6> e{expected[0][0], expected[0][1], expected[0][2], expected[1][1], expected[1][2], expected[2][2]};
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(g[i], e[i], 1e-6 * std::abs(e[5])) << i;
  }
  const auto two = two_a.information.sigmas();
  EXPECT_LT(two.xy_m, 0.4);
  EXPECT_LT(two.heading_rad, 0.05);
  PoseInformation joined = one_a.information.moved(a, b);
  joined += other_b.information;
  EXPECT_LT(joined.sigmas().xy_m, 0.5);
  EXPECT_LT(joined.sigmas().heading_rad, 0.1);
}

namespace {

// Trees at the given places, observed as Stand observes (15 m, 360 degrees, 90 % detection).
struct Trees {
  std::vector<Vec2> world;  // what the sensor sees
  LandmarkMap map;          // what the filter is given
  Trees() { map.intern_class("tree"); }
  void add(double x, double y, bool in_map = true) {
    world.emplace_back(x, y);
    if (in_map) map.add(Landmark{static_cast<std::uint32_t>(world.size()), 0, x, y, 0.0, 0.3, 0.0, 0.1});
  }
  LocalLandmarkMap observe(const Pose2& pose, RandomStream& rng) const {
    LocalLandmarkMap local;
    const Pose2 inv = pose.inverse();
    for (const Vec2& w : world) {
      const Vec2 p = inv * w;
      if (p.norm() > Stand::kRange || p.norm() < 0.5 || !rng.bernoulli(0.9)) continue;
      auto o = LocalLandmark::from_range_bearing(0, p.norm() + 0.03 * rng.normal(),
                                                 std::atan2(p.y(), p.x()) + 0.003 * rng.normal(), 0.03, 0.003);
      o.diameter = 0.3;
      o.sigma_diameter = 0.03;
      local.push_back(o);
    }
    return local;
  }
};

struct DriveResult {
  int updates = 0, converged = 0, confident = 0, nonfinite = 0;
  std::string last;
};

// Uniform over `area` (all headings), then `steps` local maps on a circle of 6 m radius around
// `centre` (0.5 m and 0.08 rad per step).
DriveResult drive_circle(const Trees& trees, const ParticleFilterOptions& o, const AreaOfInterest& area, Vec2 centre,
                         int steps) {
  ParticleFilter f(trees.map, o);
  f.initialize_uniform(area);
  RandomStream rng(21);
  Pose2 truth{centre.x() + 6.0, centre.y(), std::numbers::pi / 2};
  const Pose2 step{0.5, 0.0, 0.5 / 6.0};
  DriveResult r;
  for (int k = 0; k < steps; ++k) {
    truth = truth * step;
    f.predict(step, 0.5);
    const UpdateReport u = f.update(trees.observe(truth, rng));
    ++r.updates;
    const PoseEstimate e = f.estimate();
    if (!std::isfinite(e.pose.x) || !std::isfinite(e.pose.y) || !std::isfinite(e.pose.theta) ||
        !std::isfinite(u.ess)) {
      ++r.nonfinite;
    }
    if (u.state == LocalizationState::converged) ++r.converged;
    if (e.confident) ++r.confident;
  }
  r.last = f.summary().brief();
  return r;
}

// With and without the candidate search (on a 15 m submap): `steps` local maps, none converged,
// no estimate confident, nothing NaN.
void expect_never_converged(const Trees& trees, const AreaOfInterest& area, Vec2 centre, int steps,
                            const std::string& label) {
  for (const bool candidates : {false, true}) {
    auto o = options(candidates);
    o.candidates.submap.length_m = candidates ? 15.0 : 0.0;
    o.evidence.lost_after = 20;
    const DriveResult r = drive_circle(trees, o, area, centre, steps);
    const std::string what = fmt::format("{}, candidates {}: {}", label, candidates, r.last);
    EXPECT_EQ(r.updates, steps) << what;
    EXPECT_EQ(r.nonfinite, 0) << what;
    EXPECT_EQ(r.converged, 0) << what;
    EXPECT_EQ(r.confident, 0) << what;
  }
}

}  // namespace

// Zero, one or two landmarks (two of the same size: the swap fits as well as the truth): the run
// goes on, the state is never converged and no estimate is confident, nothing is NaN; with and
// without the candidate search.
TEST(ParticleFilter, MapsOfZeroOneOrTwoLandmarksAreNeverConverged) {
  for (int n = 0; n <= 2; ++n) {
    Trees trees;
    if (n >= 1) trees.add(50.0, 50.0);
    if (n >= 2) trees.add(54.0, 51.0);
    expect_never_converged(trees, AreaOfInterest{0.0, 100.0, 0.0, 100.0}, Vec2(50.0, 50.0), 120,
                           fmt::format("{} landmarks", n));
  }
}

// A perfect lattice (trees every 5 m over 100 m), the robot in its middle, where no edge is in
// range: every lattice shift and quarter turn fits as well as the truth; the state is never
// converged.
TEST(ParticleFilter, APerfectLatticeIsNeverConverged) {
  Trees trees;
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) trees.add(5.0 * i, 5.0 * j);
  }
  expect_never_converged(trees, AreaOfInterest{0.0, 100.0, 0.0, 100.0}, Vec2(52.5, 51.0), 80, "lattice");
}

// The robot drives 100 m outside the map among trees the map does not hold: chance fits inside the
// map never make a converged state.
TEST(ParticleFilter, ARobotOutsideTheMapIsNeverConverged) {
  const Stand stand(100.0);
  Trees trees;
  trees.map = stand.map;
  RandomStream place(8);
  for (int i = 0; i < 600; ++i) trees.add(place.uniform(160.0, 240.0), place.uniform(160.0, 240.0), false);
  expect_never_converged(trees, AreaOfInterest{0.0, 100.0, 0.0, 100.0}, Vec2(200.0, 200.0), 120, "outside");
}
