#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <tbb/task_arena.h>

#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "input_error_message.hpp"
#include "vtb/localization/particle_filter.hpp"

using namespace vtb;
using namespace vtb::localization;

namespace {

// A synthetic forest: the world's landmarks, and a "remote sensing" map of them with position
// noise (0.5 m), 5 % of the landmarks missing and 5 % false entries.
struct Synthetic {
  struct Thing {
    double x, y, diameter;
    ClassId cls;
  };
  std::vector<Thing> world;
  LandmarkMap map;
  static constexpr double kExtent = 60.0;  // world is [0, 60] x [0, 60] m
  static constexpr double kRange = 12.0;

  explicit Synthetic(std::uint64_t seed) {
    RandomStream rng(seed);
    map.intern_class("tree");
    map.intern_class("rock");
    std::uint32_t id = 1;
    for (int i = 0; i < 180; ++i) {
      const ClassId cls = rng.bernoulli(0.6) ? 0 : 1;
      const Thing t{rng.uniform(0, kExtent), rng.uniform(0, kExtent),
                    cls == 0 ? rng.uniform(0.2, 0.8) : rng.uniform(0.3, 2.0), cls};
      world.push_back(t);
      if (rng.bernoulli(0.05)) continue;  // missing from the map
      Landmark l{id++, t.cls, t.x + 0.5 * rng.normal(), t.y + 0.5 * rng.normal(), 0.0,
                 t.diameter * (1.0 + 0.1 * rng.normal()), 0.0, 0.5};
      l.diameter = std::max(0.05, l.diameter);
      map.add(l);
    }
    for (int i = 0; i < 9; ++i) {  // false map entries
      map.add(Landmark{id++, static_cast<ClassId>(i % 2), rng.uniform(0, kExtent), rng.uniform(0, kExtent), 0.0, 0.5,
                       0.0, 0.5});
    }
  }

  // What the detectors see from `pose`: range / bearing of world landmarks within range and a
  // 180-degree field of view (90 % detected), plus sometimes a false detection.
  LocalLandmarkMap observe(const Pose2& pose, RandomStream& rng) const {
    LocalLandmarkMap local;
    const Pose2 inv = pose.inverse();
    for (const auto& t : world) {
      const Vec2 p = inv * Vec2(t.x, t.y);
      const double r = p.norm();
      const double b = std::atan2(p.y(), p.x());
      if (r > kRange || std::abs(b) > std::numbers::pi / 2 || !rng.bernoulli(0.9)) continue;
      auto o = LocalLandmark::from_range_bearing(t.cls, r + 0.1 * rng.normal(), b + 0.01 * rng.normal(), 0.1,
                                                       0.01);
      o.diameter = std::max(0.05, t.diameter + 0.05 * rng.normal());
      o.sigma_diameter = 0.05;
      local.push_back(o);
    }
    if (rng.bernoulli(0.3)) {
      auto o = LocalLandmark::from_range_bearing(0, rng.uniform(1, kRange), rng.uniform(-1.5, 1.5), 0.1, 0.01);
      o.diameter = 0.5;
      local.push_back(o);
    }
    return local;
  }
};

ParticleFilterOptions test_options() {
  ParticleFilterOptions o;
  o.global_particle_count = 20000;
  o.tracking_particle_count = 1000;
  o.seed = 5;
  o.likelihood.clutter_density_per_m2 = 1.0 / 200.0;
  return o;
}

// Drives a loop through the forest: v = 1 m/s, omega = 0.05 rad/s, 10 Hz odometry with a 3 %
// turn-rate scale error and noise, a local map every 0.5 s.
struct Drive {
  Pose2 truth{20.0, 20.0, 0.3};
  RandomStream rng{77};
  double v = 1.0, omega = 0.05;

  void step(ParticleFilter& f, double dt) {
    truth = truth * Pose2{v * dt * std::cos(0.5 * omega * dt), v * dt * std::sin(0.5 * omega * dt), omega * dt};
    f.predict(v * (1.0 + 0.02 * rng.normal()), omega / 1.03 + 0.005 * rng.normal(), dt);
  }
};

double position_error(const ParticleFilter& f, const Pose2& truth) {
  const auto e = f.estimate();
  return std::hypot(e.pose.x - truth.x, e.pose.y - truth.y);
}

}  // namespace

TEST(ParticleFilter, ConvergesFromGlobalInitialization) {
  const Synthetic sim(1);
  ParticleFilter f(sim.map, test_options());
  f.initialize_uniform(AreaOfInterest{0, Synthetic::kExtent, 0, Synthetic::kExtent});
  Drive drive;
  RandomStream obs_rng(9);
  int converged_at = -1;
  for (int k = 0; k < 60 && converged_at < 0; ++k) {
    for (int s = 0; s < 5; ++s) drive.step(f, 0.1);
    const auto report = f.update(sim.observe(drive.truth, obs_rng));
    if (report.converged) converged_at = k;
  }
  ASSERT_GE(converged_at, 0) << f.summary().brief();
  EXPECT_EQ(f.mode(), FilterMode::tracking);
  // Stated tolerance: within 1 m and 0.1 rad at convergence, with 0.5 m map noise.
  EXPECT_LT(position_error(f, drive.truth), 1.0) << f.summary().brief();
  EXPECT_LT(std::abs(wrap_angle(f.estimate().pose.theta - drive.truth.theta)), 0.1);
  EXPECT_EQ(f.summary().particle_count, 1000U);
  EXPECT_GE(f.summary().global_search_iterations, 3U);
}

// A tempered global search (observation covariances x 10 until the particles gather) still
// converges as the plain one does (to within 1 m), and the option changes the search.
TEST(ParticleFilter, TemperedGlobalSearchConverges) {
  auto converge = [](double scale) {
    const Synthetic sim(1);
    ParticleFilterOptions o = test_options();
    o.global_search_covariance_scale = scale;
    ParticleFilter f(sim.map, o);
    f.initialize_uniform(AreaOfInterest{0, Synthetic::kExtent, 0, Synthetic::kExtent});
    Drive drive;
    RandomStream obs_rng(9);
    int converged_at = -1;
    double first_spread = 0.0;
    for (int k = 0; k < 80 && converged_at < 0; ++k) {
      for (int s = 0; s < 5; ++s) drive.step(f, 0.1);
      if (f.update(sim.observe(drive.truth, obs_rng)).converged) converged_at = k;
      if (k == 0) first_spread = f.summary().spread_xy_m;
    }
    return std::make_tuple(converged_at, position_error(f, drive.truth), first_spread);
  };
  const auto [plain_at, plain_error, plain_spread] = converge(1.0);
  const auto [tempered_at, tempered_error, tempered_spread] = converge(10.0);
  ASSERT_GE(plain_at, 0);
  ASSERT_GE(tempered_at, 0);
  EXPECT_LT(plain_error, 1.0);
  EXPECT_LT(tempered_error, 1.0);
  // The option acts on the search (measured spread after the first local map: 1.66 m plain,
  // 0.60 m tempered - the survivors of the flatter likelihood are regenerated more evenly).
  EXPECT_GT(std::abs(tempered_spread - plain_spread), 0.1) << plain_spread << " vs " << tempered_spread;
  ParticleFilterOptions bad = test_options();
  bad.global_search_covariance_scale = 0.5;
  EXPECT_THROW(bad.validate(), InputError);
}

TEST(ParticleFilter, TrackingErrorIsBounded) {
  const Synthetic sim(2);
  ParticleFilter f(sim.map, test_options());
  Drive drive;
  f.initialize_around(PosePrior{Pose2{drive.truth.x + 1.0, drive.truth.y - 1.0, drive.truth.theta + 0.05}, 2.0, 0.1});
  RandomStream obs_rng(10);
  double sum2 = 0.0, worst = 0.0;
  int n = 0;
  for (int k = 0; k < 120; ++k) {  // 60 s, 60 m
    for (int s = 0; s < 5; ++s) drive.step(f, 0.1);
    (void)f.update(sim.observe(drive.truth, obs_rng));
    if (k >= 10) {
      const double e = position_error(f, drive.truth);
      sum2 += e * e;
      worst = std::max(worst, e);
      ++n;
    }
    const auto est = f.estimate();
    ASSERT_TRUE(std::isfinite(est.pose.x) && std::isfinite(est.covariance.sum()));
  }
  EXPECT_EQ(f.mode(), FilterMode::tracking);
  // Stated bound: RMSE <= 0.35 m and max <= 1 m with 0.5 m map noise.
  EXPECT_LT(std::sqrt(sum2 / n), 0.35) << f.summary().brief();
  EXPECT_LT(worst, 1.0);
  EXPECT_EQ(f.summary().kidnaps, 0U);
  // (The odometry's 3 % turn-rate scale error is not observable enough on this gentle loop to
  // assert on the estimated scale; the MRCLAM evaluation exercises it.)
}

TEST(ParticleFilter, IdenticalResultsWithOneAndTwoThreads) {
  const Synthetic sim(3);
  auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    std::vector<double> out;
    arena.execute([&] {
      auto o = test_options();
      o.global_particle_count = 6000;  // several blocks of both parallel loops
      ParticleFilter f(sim.map, o);
      f.initialize_uniform(AreaOfInterest{0, Synthetic::kExtent, 0, Synthetic::kExtent});
      Drive drive;
      RandomStream obs_rng(4);
      for (int k = 0; k < 25; ++k) {
        for (int s = 0; s < 5; ++s) drive.step(f, 0.1);
        (void)f.update(sim.observe(drive.truth, obs_rng));
      }
      const auto p = f.particles();
      out.insert(out.end(), p.x.begin(), p.x.end());
      out.insert(out.end(), p.theta.begin(), p.theta.end());
      out.insert(out.end(), p.log_weight.begin(), p.log_weight.end());
      const auto e = f.estimate();
      out.push_back(e.pose.x);
      out.push_back(e.covariance(2, 2));
    });
    return out;
  };
  const auto one = run(1);
  const auto two = run(2);
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t i = 0; i < one.size(); ++i) ASSERT_EQ(one[i], two[i]) << "value " << i;  // bit-identical
}

TEST(ParticleFilter, NonFiniteInputsAreSkippedAndOutputIsNeverNaN) {
  const Synthetic sim(4);
  auto o = test_options();
  o.global_particle_count = 2000;
  ParticleFilter f(sim.map, o);
  f.initialize_uniform(AreaOfInterest{0, Synthetic::kExtent, 0, Synthetic::kExtent});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  f.predict(nan, 0.1, 0.1);
  f.predict(1.0, inf, 0.1);
  f.predict(Pose2{nan, 0, 0}, 0.1);
  EXPECT_EQ(f.summary().skipped_predictions, 3U);
  LocalLandmarkMap local;
  local.push_back(LocalLandmark::at(0, nan, 1.0, 0.2));
  local.push_back(LocalLandmark::at(0, 1.0, inf, 0.2));
  auto bad_cov = LocalLandmark::at(1, 1.0, 1.0, 0.2);
  bad_cov.cov_xx = nan;
  local.push_back(bad_cov);
  auto bad_size = LocalLandmark::at(1, 1.0, 1.0, 0.2);
  bad_size.diameter = inf;
  local.push_back(bad_size);
  local.push_back(LocalLandmark::at(kUnknownClass, 1.0, 1.0, 0.2));
  local.push_back(LocalLandmark::at(0, 3.0, 1.0, 0.2));  // the one valid observation
  const auto report = f.update(local);
  EXPECT_EQ(report.skipped_nonfinite, 4U);
  EXPECT_EQ(report.skipped_unknown_class, 1U);
  EXPECT_EQ(report.used, 1U);
  // Only invalid observations: nothing to weigh, nothing breaks.
  local.pop_back();
  (void)f.update(local);
  (void)f.update(LocalLandmarkMap{});
  // Observations that match nothing anywhere (far outside the map): the clutter floor keeps
  // every weight finite.
  (void)f.update(LocalLandmarkMap{LocalLandmark::at(0, 5000.0, 0.0, 0.1)});
  const auto e = f.estimate();
  EXPECT_TRUE(std::isfinite(e.pose.x) && std::isfinite(e.pose.y) && std::isfinite(e.pose.theta));
  EXPECT_TRUE(e.covariance.allFinite());
  for (double w : f.particles().log_weight) ASSERT_TRUE(std::isfinite(w));
  EXPECT_TRUE(std::isfinite(f.summary().ess));
}

TEST(ParticleFilter, RejectsBadConfigurationAndUse) {
  const Synthetic sim(5);
  auto zero = test_options();
  zero.global_particle_count = 0;
  EXPECT_THROW(ParticleFilter(sim.map, zero), InputError);
  zero = test_options();
  zero.tracking_particle_count = 0;
  EXPECT_THROW(ParticleFilter(sim.map, zero), InputError);
  auto bad = test_options();
  bad.likelihood.clutter_probability = 1.5;
  EXPECT_THROW(ParticleFilter(sim.map, bad), InputError);
  bad = test_options();
  bad.threshold_end = bad.threshold_start + 1.0;
  EXPECT_THROW(ParticleFilter(sim.map, bad), InputError);
  EXPECT_NO_THROW(ParticleFilter(LandmarkMap{}, test_options()));  // an empty map: searching (global_localization_test)
  ParticleFilter f(sim.map, test_options());
  EXPECT_THROW((void)f.update(LocalLandmarkMap{}), InputError);  // not initialized
  EXPECT_THROW(f.initialize_uniform(AreaOfInterest{1, 0, 0, 1}), InputError);
  EXPECT_THROW(f.initialize_around(PosePrior{Pose2{}, 0.0, 0.1}), InputError);
  f.initialize_around(PosePrior{Pose2{}, 1.0, std::numeric_limits<double>::infinity()});  // unknown heading
  EXPECT_THROW(f.predict(1.0, 0.0, -0.1), InputError);
  auto named = test_options();
  named.resampling = parse_resampling_scheme("residual");
  EXPECT_NO_THROW(ParticleFilter(sim.map, named));
}

TEST(ParticleFilter, DetectsKidnappingAndRelocalizes) {
  const Synthetic sim(6);
  auto o = test_options();
  o.kidnap.patience = 5;
  ParticleFilter f(sim.map, o);
  Drive drive;
  f.initialize_around(PosePrior{drive.truth, 0.3, 0.05});
  RandomStream obs_rng(12);
  for (int k = 0; k < 20; ++k) {
    for (int s = 0; s < 5; ++s) drive.step(f, 0.1);
    (void)f.update(sim.observe(drive.truth, obs_rng));
  }
  ASSERT_EQ(f.mode(), FilterMode::tracking);
  drive.truth = Pose2{45.0, 40.0, -2.0};  // carried away
  bool kidnapped = false;
  bool relocalized = false;
  for (int k = 0; k < 80 && !relocalized; ++k) {
    for (int s = 0; s < 5; ++s) drive.step(f, 0.1);
    const auto r = f.update(sim.observe(drive.truth, obs_rng));
    kidnapped = kidnapped || r.kidnapped;
    relocalized = kidnapped && f.mode() == FilterMode::tracking && position_error(f, drive.truth) < 1.0;
  }
  EXPECT_TRUE(kidnapped) << f.summary().brief();
  EXPECT_TRUE(relocalized) << f.summary().brief();
}

TEST(LandmarkLikelihood, ClutterFloorBoundsTheCostOfAnUnmatchedObservation) {
  LandmarkMap map;
  map.add(1, "tree", 10.0, 0.0, 0, 0.5, 0, 0.2);
  map.add(2, "rock", 0.0, 10.0, 0, 1.0, 0, 0.2);
  const LandmarkLikelihood model(map, LikelihoodOptions{});
  auto tree = LocalLandmark::at(0, 10.0, 0.0, 0.1);
  tree.diameter = 0.5;
  const auto z = model.prepare(LocalLandmarkMap{tree});
  const double hit = model.log_likelihood(z, 0, 0, 0);
  const double miss = model.log_likelihood(z, 0, 5, 0);
  EXPECT_GT(hit, miss);
  EXPECT_DOUBLE_EQ(miss, model.log_floor());  // a miss costs exactly the clutter floor
  // Same place, wrong class: no match.
  const auto z_rock = model.prepare(LocalLandmarkMap{LocalLandmark::at(1, 10.0, 0.0, 0.1)});
  EXPECT_DOUBLE_EQ(model.log_likelihood(z_rock, 0, 0, 0), model.log_floor());
  // Size similarity: a 2 m "tree" matches the 0.5 m tree worse.
  auto big = tree;
  big.diameter = 2.0;
  EXPECT_LT(model.log_likelihood(model.prepare(LocalLandmarkMap{big}), 0, 0, 0), hit);
  EXPECT_EQ(model.matched(z, 0, 0, 0), 1U);
  EXPECT_EQ(model.matched(z, 0, 5, 0), 0U);
}

// The filter's ambiguity monitor holds the map's self-similarities (find_self_similarities, tested
// on its own) when, and only when, ambiguity.check is on.
TEST(ParticleFilter, HoldsTheSelfSimilaritiesOfTheMapWhenChecking) {
  LandmarkMap map;  // six same-class landmarks, point-symmetric about (5, 3), one off-symmetry landmark
  map.intern_class("tube");
  const std::vector<std::pair<double, double>> pts = {{1, 1}, {9, 5}, {2, 5}, {8, 1}, {4, 0}, {6, 6}, {5, 2.5}};
  std::uint32_t id = 1;
  for (auto [x, y] : pts) map.add(Landmark{id++, 0, x, y, 0.0, 0.0, 0.0, 0.02});
  ParticleFilterOptions o;
  o.global_particle_count = 100;
  o.tracking_particle_count = 100;
  EXPECT_TRUE(ParticleFilter(map, o).ambiguity_monitor().self_similarities().empty());
  o.ambiguity.check = true;
  const ParticleFilter filter(map, o);
  const auto expected = find_self_similarities(map, o.ambiguity);
  ASSERT_EQ(expected.size(), 1u);
  ASSERT_EQ(filter.ambiguity_monitor().self_similarities().size(), 1u);
  EXPECT_EQ(filter.ambiguity_monitor().self_similarities()[0], expected[0]);
}

// ParticleFilterOptions::validate() checks its own fields and delegates to every stage's
// validate(); the message names the field by its path.
TEST(ParticleFilter, OptionValidationNamesTheFieldOfEveryStage) {
  auto message = [](auto&& change) {
    ParticleFilterOptions o;
    change(o);
    return vtb::localization::test::input_error_message([&] { o.validate(); });
  };
  EXPECT_EQ(message([](ParticleFilterOptions& o) { o.kidnap.patience = 0; }),
            "particle filter option kidnap.patience = 0 (must be > 0)");
  EXPECT_EQ(message([](ParticleFilterOptions& o) { o.motion.xy_var_per_s = -1.0; }),
            "particle filter option motion.xy_var_per_s = -1 (must be >= 0 and finite)");
  EXPECT_EQ(message([](ParticleFilterOptions& o) { o.tracking_particle_count = 0; }),
            "particle filter option tracking_particle_count = 0 (must be > 0)");
  const std::pair<const char*, void (*)(ParticleFilterOptions&)> stages[] = {
      {"pause_recovery.fraction", [](ParticleFilterOptions& o) { o.pause_recovery.fraction = 2.0; }},
      {"range_bias.max_spread_m", [](ParticleFilterOptions& o) { o.range_bias.max_spread_m = 0.0; }},
      {"turn_rate_calibration.min_turn_rad", [](ParticleFilterOptions& o) { o.turn_rate_calibration.min_turn_rad = 0.0; }},
      {"ambiguity.match_tolerance_m", [](ParticleFilterOptions& o) { o.ambiguity.match_tolerance_m = -1.0; }},
      {"likelihood option gate_sigma", [](ParticleFilterOptions& o) { o.likelihood.gate_sigma = 0.0; }},
  };
  for (const auto& [field, change] : stages) EXPECT_NE(message(change).find(field), std::string::npos) << field;
  EXPECT_EQ(message([](ParticleFilterOptions&) {}), "(no InputError)");
}

TEST(LandmarkLikelihood, RangeBiasShiftsTheMatchAlongTheLineOfSight) {
  LandmarkMap map;
  map.intern_class("tube");
  map.add(Landmark{1, 0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.02});
  map.add(Landmark{2, 0, 0.0, 8.0, 0.0, 0.0, 0.0, 0.02});
  LandmarkLikelihood lik(map, LikelihoodOptions{});
  // Landmark 1 seen from the origin 0.3 m too far.
  const std::vector<LocalLandmark> obs = {LocalLandmark::from_range_bearing(0, 5.3, 0.0, 0.1, 0.01)};
  const auto z = lik.prepare(obs);
  const double biased = lik.log_likelihood(z, 0.0, 0.0, 0.0);
  lik.set_range_bias({0.3, 0.0});
  const double corrected = lik.log_likelihood(z, 0.0, 0.0, 0.0);
  EXPECT_GT(corrected, biased + 1.0);
  const auto m = lik.best_match(z.items[0], 0.0, 0.0, 0.0);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->landmark, 0u);
  EXPECT_THROW(lik.set_range_bias({0.1}), InputError);
}

TEST(ParticleFilter, ShadowCloudsMoveTheFilterOffAMirroredPose) {
  // The point-symmetric map above; the filter starts (confidently) on the mirrored pose. The one
  // off-symmetry landmark makes the true pose explain the sightings better, and the tracked
  // alternative cloud (AmbiguityOptions::shadow_particles) must win and move the filter there.
  LandmarkMap map;
  map.intern_class("tube");
  const std::vector<std::pair<double, double>> pts = {{1, 1}, {9, 5}, {2, 5}, {8, 1}, {4, 0}, {6, 6}, {5, 2.5}};
  std::uint32_t id = 1;
  for (auto [x, y] : pts) map.add(Landmark{id++, 0, x, y, 0.0, 0.0, 0.0, 0.02});
  ParticleFilterOptions o;
  o.global_particle_count = 2000;
  o.tracking_particle_count = 1000;
  o.seed = 4;
  o.ambiguity.check = true;
  o.ambiguity.shadow_particles = 300;
  o.kidnap.detection = false;
  ParticleFilter filter(map, o);
  ASSERT_EQ(filter.ambiguity_monitor().self_similarities().size(), 1u);
  Pose2 truth{3.0, 3.0, 0.0};
  filter.initialize_around(PosePrior{filter.ambiguity_monitor().self_similarities()[0] * truth, 0.05, 0.02});
  RandomStream rng(8);
  for (int k = 0; k < 60; ++k) {  // turning on the spot, a local map every 0.5 s
    for (int s = 0; s < 5; ++s) {
      truth = truth * Pose2{0.0, 0.0, 0.02};
      filter.predict(0.0, 0.2, 0.1);
    }
    LocalLandmarkMap local;
    const Pose2 inv = truth.inverse();
    for (auto [x, y] : pts) {
      const Vec2 p = inv * Vec2(x, y);
      const double b = std::atan2(p.y(), p.x());
      if (std::abs(b) > 1.0) continue;
      local.push_back(LocalLandmark::from_range_bearing(0, p.norm() + 0.05 * rng.normal(), b + 0.01 * rng.normal(),
                                                              0.05, 0.01));
    }
    (void)filter.update(local);
  }
  EXPECT_GE(filter.summary().mode_switches, 1u);
  const auto e = filter.estimate();
  EXPECT_EQ(e.mode, FilterMode::tracking);
  // Stated tolerance: back on the true pose within 0.2 m and 0.1 rad.
  EXPECT_LT(std::hypot(e.pose.x - truth.x, e.pose.y - truth.y), 0.2) << filter.summary().brief();
  EXPECT_LT(std::abs(wrap_angle(e.pose.theta - truth.theta)), 0.1);
}

// log_likelihoods() scores compact blocks of particles against per-block candidate lists and
// spread-out blocks with one grid query per particle; both must equal log_likelihood() exactly,
// with mixed map sigmas, a wide component, sizes, range biases and a non-finite pose.
TEST(LandmarkLikelihood, BatchEvaluationEqualsSinglePoseEvaluationBitForBit) {
  RandomStream rng(17);
  LandmarkMap map;
  const char* classes[] = {"tree", "rock"};
  for (std::uint32_t i = 0; i < 3000; ++i)
    map.add(i, classes[i % 2], rng.uniform(0, 300), rng.uniform(0, 300), 0, rng.uniform(0.2, 1.5), 0,
            i % 7 == 0 ? 1.2 : 0.5);
  LikelihoodOptions options;
  options.wide_weight = 0.2;
  LandmarkLikelihood model(map, options);
  std::vector<double> bias(map.size());
  for (auto& b : bias) b = 0.1 * rng.normal();
  model.set_range_bias(bias);
  // Observations of the landmarks around (150, 150) seen from heading 0.4.
  const Pose2 truth{150, 150, 0.4};
  LocalLandmarkMap local;
  for (std::size_t k = 0; k < map.size() && local.size() < 15; ++k) {
    const auto& l = map[k];
    if (std::hypot(l.x - truth.x, l.y - truth.y) > 12.0) continue;
    const Vec2 p = truth.inverse() * Vec2(l.x + 0.3 * rng.normal(), l.y + 0.3 * rng.normal());
    auto o = LocalLandmark::at(l.class_id, p.x(), p.y(), 0.2 + 0.1 * static_cast<double>(local.size() % 3));
    o.diameter = l.diameter * (1.0 + 0.1 * rng.normal());
    local.push_back(o);
  }
  ASSERT_GE(local.size(), 10u);
  const auto z = model.prepare(local);
  for (const double spread_m : {1.0, 200.0}) {  // tracking cloud (lists) and global search (grid)
    std::vector<double> x, y, theta;
    for (int i = 0; i < 700; ++i) {
      x.push_back(truth.x + spread_m * rng.normal());
      y.push_back(truth.y + spread_m * rng.normal());
      theta.push_back(truth.theta + 0.05 * spread_m * rng.normal());
    }
    x[300] = std::numeric_limits<double>::quiet_NaN();  // one bad particle in a compact block
    std::vector<double> out(x.size());
    model.log_likelihoods(z, x, y, theta, out);
    std::size_t better_than_floor = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double single = model.log_likelihood(z, x[i], y[i], theta[i]);
      if (std::isnan(single)) {
        EXPECT_TRUE(std::isnan(out[i])) << i;
        continue;
      }
      ASSERT_EQ(out[i], single) << "particle " << i << " spread " << spread_m;
      if (single > static_cast<double>(z.size()) * model.log_floor() + 1.0) ++better_than_floor;
    }
    EXPECT_GT(better_than_floor, spread_m < 10.0 ? 600u : 0u) << spread_m;  // the lists found matches
  }
}

// A sighting pause with a biased odometry turn rate (the truth drives straight, the odometry
// reports a slow turn): the heading error grows linearly and swings the driven path about the
// pause's start. Pause recovery spreads part of the cloud by that rotation before the first local
// map after the pause, so the filter finds the truth again within a few local maps; without it the
// narrow cloud stays off for longer (map noise 0.5 m bounds both).
TEST(ParticleFilter, PauseRecoveryCoversTheOdometryErrorOfAPause) {
  auto run = [](bool recover) {
    const Synthetic sim(4);
    ParticleFilterOptions o = test_options();
    o.motion.heading_var_per_m = 1e-5;  // the odometry claims to be good
    o.motion.heading_var_per_rad = 1e-5;
    o.motion.lateral_var_per_m = 1e-4;
    o.estimate_omega_scale = false;
    if (recover) {
      o.pause_recovery.min_pause_s = 10.0;
      o.pause_recovery.sigma_heading_per_s = 0.004;
      o.pause_recovery.fraction = 0.5;
    }
    ParticleFilter f(sim.map, o);
    Pose2 truth{15.0, 30.0, 0.0};
    f.initialize_around(PosePrior{truth, 0.3, 0.05});
    RandomStream obs_rng(12);
    auto drive = [&](double seconds, double odometry_omega_bias) {
      for (int s = 0; s < static_cast<int>(seconds * 10.0 + 0.5); ++s) {
        truth = truth * Pose2{0.1, 0.0, 0.0};  // 1 m/s straight
        f.predict(1.0, odometry_omega_bias, 0.1);
      }
    };
    for (int k = 0; k < 20; ++k) {  // 10 s of tracking
      drive(0.5, 0.0);
      (void)f.update(sim.observe(truth, obs_rng));
    }
    drive(25.0, 0.006);  // 25 s pause: 0.15 rad of heading error, ~1.9 m off at its end
    const double after_pause = position_error(f, truth);
    std::vector<double> errors;
    for (int k = 0; k < 4; ++k) {
      (void)f.update(sim.observe(truth, obs_rng));
      errors.push_back(position_error(f, truth));
      drive(0.5, 0.0);
    }
    return std::make_tuple(after_pause, errors, f.summary().pause_recoveries);
  };
  const auto [off_pause, off, off_count] = run(false);
  const auto [on_pause, on, on_count] = run(true);
  EXPECT_EQ(off_count, 0U);
  EXPECT_EQ(on_count, 1U);  // one pause, one recovery
  EXPECT_GT(off_pause, 1.0);  // the pause really put the estimate off
  EXPECT_GT(on_pause, 1.0);
  // Measured (seed 5, map noise 0.5 m): after 4 local maps 0.62 m with recovery, 0.88 m without.
  EXPECT_LT(on.back(), 0.7);
  EXPECT_LT(on.back(), 0.8 * off.back());
  EXPECT_LT(on.front(), 0.8 * off.front());
}
