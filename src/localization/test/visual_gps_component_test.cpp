// localization.visual_gps on a synthetic board: a fixed map of trees, a fake odometry source (the
// true commands of a circular drive) and a fake detector (the trees within range of the true pose,
// with noise from its own seeded stream). Convergence from a uniform initialization and tracking
// accuracy, identical outputs with 1 and 2 TBB threads, NaN observations counted, bad parameters.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "vtb/board/board.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/localization/visual_gps_component.hpp"

namespace vtb::localization {
namespace {

// The true motion: a circle from (20, 20, 0) with v = 0.5 m/s, omega = 0.05 rad/s from t = 0.
constexpr double kV = 0.5, kW = 0.05;
Pose2 truth_at(double t) {
  const double th0 = 0.0, x0 = 20.0, y0 = 20.0;
  return {x0 + kV / kW * (std::sin(th0 + kW * t) - std::sin(th0)), y0 - kV / kW * (std::cos(th0 + kW * t) - std::cos(th0)),
          wrap_angle(th0 + kW * t)};
}

std::shared_ptr<const LandmarkMap> tree_map() {
  auto map = std::make_shared<LandmarkMap>();
  RandomStream rng(7);
  for (std::uint32_t id = 1; id <= 60; ++id) map->add(id, "tree", rng.uniform(0.0, 40.0), rng.uniform(0.0, 40.0), 0.0, 0.0, 0.0, 0.05);
  return map;
}

class FakeOdometry final : public Component {
 public:
  explicit FakeOdometry(const ComponentContext& ctx) : Component(ctx) { periodic(20.0); }
  void tick(TimeNs now) override {
    Odometry o;
    o.linear_velocity_mps = kV;
    o.angular_velocity_radps = kW;
    out.publish(now, o);
  }
  Output<Odometry>& out = output<Odometry>("out", "true commands");
};

class FakeDetector final : public Component {
 public:
  explicit FakeDetector(const ComponentContext& ctx) : Component(ctx) { periodic(2.0); }
  void tick(TimeNs now) override {
    const LandmarkMap* map = resources()->find<LandmarkMap>();
    const Pose2 pose = truth_at(ns_to_seconds(now));
    const Pose2 inv = pose.inverse();
    LandmarkObservations z;
    for (const Landmark& l : map->landmarks()) {
      const Vec2 p = inv * Vec2(l.x, l.y);
      if (p.norm() > 8.0) continue;
      ::vtb::LandmarkObservation o;
      o.landmark_class = "trunk";  // mapped to the map's "tree" by class_map
      o.x_m = p.x() + rng().normal(0.0, 0.05);
      o.y_m = p.y() + rng().normal(0.0, 0.05);
      o.range_m = std::hypot(o.x_m, o.y_m);
      o.bearing_rad = std::atan2(o.y_m, o.x_m);
      if (const auto& d = range_distortion.value(); !d.empty()) {  // range depends on the place in the image
        const double b = std::min(std::abs(o.bearing_rad), 1.0);  // as range_correction_bearing clamps it
        const double f = 1.0 + d[0] + d[1] * b * b;
        o.x_m *= f;
        o.y_m *= f;
        o.range_m *= f;
      }
      o.covariance = {0.04, 0.0, 0.0, 0.04};  // reported 0.2 m (a wider basin for the global search)
      o.identity = l.id;
      z.landmarks.push_back(o);
    }
    for (std::int64_t k = 0; k < *nan_count; ++k) {
      ::vtb::LandmarkObservation o;
      o.landmark_class = "trunk";
      o.x_m = std::nan("");
      o.y_m = 1.0;
      o.covariance = {0.0025, 0.0, 0.0, 0.0025};
      z.landmarks.push_back(o);
    }
    ::vtb::LandmarkObservation robot;  // another robot: ignored
    robot.landmark_class = "robot";
    robot.x_m = 2.0;
    robot.covariance = {0.01, 0.0, 0.0, 0.01};
    z.landmarks.push_back(robot);
    out.publish(now, std::move(z));
  }
  Output<LandmarkObservations>& out = output<LandmarkObservations>("out", "trees in range");
  Param<std::int64_t>& nan_count = param("nan_count", 0).doc("NaN observations added to each local map");
  Param<std::vector<double>>& range_distortion =
      param<std::vector<double>>("range_distortion", std::vector<double>{})
          .doc("[c0, c2]: observations scaled by 1 + c0 + c2 b^2, b = |bearing| clamped to 1 rad");
};

// GPS at 1 Hz: the true position + `offset_m` in x, sigma 1 m.
class FakeGps final : public Component {
 public:
  explicit FakeGps(const ComponentContext& ctx) : Component(ctx) { periodic(1.0); }
  void tick(TimeNs now) override {
    const Pose2 p = truth_at(ns_to_seconds(now));
    GpsFix f;
    f.status = GpsFix::Status::kFix;
    f.position = {p.x + *offset_m, p.y, 0.0};
    f.covariance = {1.0, 0, 0, 0, 1.0, 0, 0, 0, 4.0};
    out.publish(now, f);
  }
  Output<GpsFix>& out = output<GpsFix>("out", "GPS");
  Param<double>& offset_m = param<double>("offset_m", 0.0).doc("x offset of the fixes");
};

template <Payload T>
class Sink final : public Component {
 public:
  explicit Sink(const ComponentContext& ctx) : Component(ctx) {}
  void react(TimeNs) override {
    in.consume([&](const Sample<T>& s) { samples.push_back(s); });
  }
  Input<T>& in = input<T>("in", InputKind::kTrigger, "anything", 64);
  std::vector<Sample<T>> samples;
};

const Registry& registry() {
  static const Registry r = [] {
    Registry reg;
    register_board_types(reg);
    reg.add_payload<Odometry>();
    reg.add_payload<GpsFix>();
    reg.add_payload<CompassHeading>();
    reg.add_payload<LandmarkObservations>();
    reg.add_payload<::vtb::FilterStatistics>();
    register_localization_types(reg);
    reg.add_component<FakeOdometry>("test.odometry", ComponentKind::kUtility, "");
    reg.add_component<FakeDetector>("test.detector", ComponentKind::kUtility, "");
    reg.add_component<Sink<GpsFix>>("test.fix_sink", ComponentKind::kUtility, "");
    reg.add_component<FakeGps>("test.gps", ComponentKind::kUtility, "");
    reg.add_component<Sink<::vtb::FilterStatistics>>("test.stats_sink", ComponentKind::kUtility, "");
    return reg;
  }();
  return r;
}

/// The Visual GPS's parameters: the defaults of these tests, each replaced by the entry of the
/// same key in `overrides` ("key: value, key: value"; a mapping must not repeat a key).
std::string vgps_param_text(const std::string& overrides) {
  std::vector<std::string> entries;
  std::string current;
  int depth = 0;
  bool quoted = false;
  for (const char c : overrides) {
    if (c == '"') quoted = !quoted;
    if (!quoted && c == '[') ++depth;
    if (!quoted && c == ']') --depth;
    if (!quoted && depth == 0 && c == ',') {
      entries.push_back(current);
      current.clear();
      continue;
    }
    current += c;
  }
  if (!current.empty()) entries.push_back(current);
  const auto key_of = [](const std::string& entry) {
    const auto b = entry.find_first_not_of(' ');
    return entry.substr(b, entry.find(':') - b);
  };
  std::set<std::string> keys;
  for (const auto& e : entries) keys.insert(key_of(e));
  const std::vector<std::string> defaults{"global_particles: 20000", "tracking_particles: 800", "area: [14, 26, 14, 26]",
                                          "class_map: \"trunk=tree\"", "ignore_classes: robot",
                                          "min_global_iterations: 10", "threshold_end: 12"};
  std::string text;
  for (const auto& d : defaults) {
    if (keys.count(key_of(d)) != 0) continue;
    if (!text.empty()) text += ", ";
    text += d;
  }
  for (const auto& e : entries) {
    if (!text.empty()) text += ",";
    text += e;
  }
  return text;
}

std::string scenario_text(const std::string& vgps_params, int nan_count = 0, double duration = 40.0,
                          std::optional<double> gps_offset_m = std::nullopt, const std::string& detector_params = "") {
  return "seed: 3\nduration: " + std::to_string(duration) +
         "\ncomponents:\n" +
         (gps_offset_m ? "  - {name: gps, type: test.gps, params: {offset_m: " + std::to_string(*gps_offset_m) + "}}\n"
                       : std::string()) +
         "  - {name: odo, type: test.odometry}\n"
         "  - {name: det, type: test.detector, params: {nan_count: " + std::to_string(nan_count) +
         (detector_params.empty() ? "" : ", " + detector_params) + "}}\n"
         "  - name: vgps\n    type: localization.visual_gps\n    params: {" + vgps_param_text(vgps_params) + "}\n"
         "  - {name: fixes, type: test.fix_sink}\n"
         "  - {name: stats, type: test.stats_sink}\n"
         "connections:\n"
         "  - odo.out -> vgps.odometry\n"
         "  - det.out -> vgps.landmarks\n"
         "  - vgps.fix -> fixes.in\n"
         "  - vgps.statistics -> stats.in\n" + (gps_offset_m ? "  - gps.out -> vgps.gps\n" : "");
}

struct RunResult {
  std::vector<Sample<GpsFix>> fixes;
  std::vector<Sample<::vtb::FilterStatistics>> stats;
  nlohmann::json report;
};

RunResult run(const std::string& vgps_params, int nan_count = 0, double duration = 40.0,
              std::optional<double> gps_offset_m = std::nullopt, const std::string& detector_params = "") {
  Resources resources;
  resources.put(tree_map());
  const Scenario s =
      parse_scenario(scenario_text(vgps_params, nan_count, duration, gps_offset_m, detector_params), "test.yaml");
  Board board(s, registry(), &resources);
  SchedulerOptions o;
  o.duration = seconds_to_ns(duration);
  Scheduler(board, o).run();
  RunResult r;
  r.fixes = static_cast<Sink<GpsFix>&>(board.get("fixes")).samples;
  r.stats = static_cast<Sink<::vtb::FilterStatistics>&>(board.get("stats")).samples;
  r.report = board.get("vgps").report();
  return r;
}

TEST(VisualGpsComponent, ConvergesFromUniformInitAndTracks) {
  const RunResult r = run("");
  ASSERT_FALSE(r.fixes.empty());
  std::optional<double> converged_at;
  double max_error = 0.0, max_heading_error = 0.0;
  std::size_t tracked = 0;
  for (const auto& s : r.fixes) {
    const GpsFix& f = *s.payload;
    for (double v : f.position) ASSERT_TRUE(std::isfinite(v));
    for (double v : f.covariance) ASSERT_TRUE(std::isfinite(v));
    EXPECT_TRUE(f.has_heading);
    EXPECT_EQ(s.frame.name(), "map");
    if (f.status != GpsFix::Status::kEstimate) {
      EXPECT_FALSE(converged_at.has_value()) << "lost track at " << ns_to_seconds(s.stamp);
      continue;
    }
    const double t = ns_to_seconds(s.stamp);
    if (!converged_at) converged_at = t;
    const Pose2 g = truth_at(t);
    max_error = std::max(max_error, std::hypot(f.position[0] - g.x, f.position[1] - g.y));
    max_heading_error = std::max(max_heading_error, std::abs(wrap_angle(f.heading_rad - g.theta)));
    EXPECT_GT(f.covariance[0], 0.0);
    EXPECT_GT(f.heading_variance_rad2, 0.0);
    ++tracked;
  }
  ASSERT_TRUE(converged_at.has_value());
  // Converges within 10 s (20 local maps of ~10 trees); tracks within 0.3 m / 0.1 rad (detector
  // noise 5 cm, exact odometry). Measured: converged at 5.5 s, max error 0.09 m / 0.03 rad.
  EXPECT_LT(*converged_at, 10.0);
  EXPECT_LT(max_error, 0.3);
  EXPECT_LT(max_heading_error, 0.1);
  EXPECT_GT(tracked, 50u);
  RecordProperty("converged_at_s", std::to_string(*converged_at));
  RecordProperty("max_error_m", std::to_string(max_error));
  RecordProperty("max_heading_error_rad", std::to_string(max_heading_error));
  // The statistics follow every update; the report counts the ignored robot sightings.
  ASSERT_EQ(r.stats.size(), r.fixes.size());
  EXPECT_EQ(r.stats.back().payload->mode, "tracking");
  EXPECT_EQ(r.stats.back().payload->particle_count, 800u);
  EXPECT_GT(r.stats.back().payload->matched_landmarks, 0u);
  EXPECT_EQ(r.report["observations_ignored"].get<std::uint64_t>(), r.fixes.size());
  EXPECT_EQ(r.report["observations_nonfinite"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(r.report["kidnaps"].get<std::uint64_t>(), 0u);
  // The time in each state is the statistics' state held from one update to the next, in the
  // report and as run metrics; this run (a consistent model) ends converged.
  std::map<std::string, double> held;
  for (std::size_t k = 0; k + 1 < r.stats.size(); ++k)
    held[r.stats[k].payload->state] += ns_to_seconds(r.stats[k + 1].stamp) - ns_to_seconds(r.stats[k].stamp);
  for (const char* state : {"searching", "ambiguous", "converged"}) {
    EXPECT_NEAR(r.report[std::string("time_") + state + "_s"].get<double>(), held[state], 1e-9) << state;
    EXPECT_EQ(r.report["metrics"][std::string("vgps_time_") + state + "_s"], r.report[std::string("time_") + state + "_s"]);
  }
  EXPECT_EQ(r.stats.back().payload->state, "converged");
  EXPECT_EQ(r.report["state"], "converged");
  EXPECT_GT(held["converged"], 0.5 * (ns_to_seconds(r.stats.back().stamp) - ns_to_seconds(r.stats.front().stamp)));
}

TEST(VisualGpsComponent, IdentityModeUsesTheObservationsIdentity) {
  const RunResult r = run("use_identity: true", 0, 20.0);
  ASSERT_FALSE(r.fixes.empty());
  const auto& last = r.fixes.back();
  ASSERT_EQ(last.payload->status, GpsFix::Status::kEstimate);
  const Pose2 g = truth_at(ns_to_seconds(last.stamp));
  EXPECT_LT(std::hypot(last.payload->position[0] - g.x, last.payload->position[1] - g.y), 0.2);
  EXPECT_EQ(r.report["observations_unknown"].get<std::uint64_t>(), 0u);
}

// A camera whose range is 8 % too long in the image centre and ~12 % too short at 1 rad off axis
// (apparent-size ranging through a distorting lens): range_correction_bearing with the matching
// coefficients undoes it, in both covariance paths (the detector's and range / bearing sigmas).
TEST(VisualGpsComponent, RangeCorrectionBearingUndoesABearingDependentRangeError) {
  const std::string distorted = "range_distortion: [0.08, -0.2]";
  auto rms_after = [](const RunResult& r, double t0) {
    double s2 = 0.0;
    int n = 0;
    for (const auto& f : r.fixes) {
      if (ns_to_seconds(f.stamp) < t0 || f.payload->status != GpsFix::Status::kEstimate) continue;
      const Pose2 g = truth_at(ns_to_seconds(f.stamp));
      s2 += std::pow(f.payload->position[0] - g.x, 2) + std::pow(f.payload->position[1] - g.y, 2);
      ++n;
    }
    return n > 0 ? std::sqrt(s2 / n) : 1e9;
  };
  const double plain = rms_after(run("", 0, 30.0, std::nullopt, distorted), 10.0);
  const double corrected = rms_after(run("range_correction_bearing: [0.08, -0.2]", 0, 30.0, std::nullopt, distorted), 10.0);
  const double corrected_rb = rms_after(
      run("range_correction_bearing: [0.08, -0.2], sigma_range_m: 0.1, sigma_bearing_rad: 0.01", 0, 30.0, std::nullopt,
          distorted),
      10.0);
  const double clean = rms_after(run("", 0, 30.0), 10.0);
  // Stated: the correction brings the error back to within 5 cm of the undistorted run, and the
  // distortion without it costs more than that.
  EXPECT_LT(corrected, clean + 0.05) << "plain " << plain << " clean " << clean;
  EXPECT_LT(corrected_rb, clean + 0.05);
  EXPECT_GT(plain, corrected + 0.05);
  // A factor that is not positive over the field of view is an input error.
  EXPECT_THROW(run("range_correction_bearing: [0.0, -2.0]", 0, 1.0), InputError);
  EXPECT_THROW(run("range_correction_bearing: [0.0, 0.1, 0.1, 0.1]", 0, 1.0), InputError);
}

TEST(VisualGpsComponent, GpsPriorAndJumpDetection) {
  // init: gps around the first fix (sigma 1 m, heading unknown): converges, no jumps.
  const RunResult prior = run("init: gps, area: [], jump_sigma: 5", 0, 20.0, 0.0);
  EXPECT_EQ(prior.report["init"], "gps");
  ASSERT_FALSE(prior.fixes.empty());
  const auto& last = prior.fixes.back();
  ASSERT_EQ(last.payload->status, GpsFix::Status::kEstimate);
  const Pose2 g = truth_at(ns_to_seconds(last.stamp));
  EXPECT_LT(std::hypot(last.payload->position[0] - g.x, last.payload->position[1] - g.y), 0.3);
  EXPECT_GT(prior.report["jump_checks"].get<std::uint64_t>(), 10u);
  EXPECT_EQ(prior.report["jumps"].get<std::uint64_t>(), 0u);
  // GPS 10 m off (10 sigma) while the filter tracks the landmarks: every checked fix is a jump.
  const RunResult off = run("jump_sigma: 5", 0, 20.0, 10.0);
  EXPECT_GT(off.report["jumps"].get<std::uint64_t>(), 10u);
  EXPECT_EQ(off.report["jumps"], off.report["jump_checks"]);
  EXPECT_EQ(off.stats.back().payload->jumps, off.report["jumps"].get<std::uint64_t>());
}

TEST(VisualGpsComponent, SameOutputsWithOneAndTwoThreads) {
  RunResult one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = run("", 0, 15.0);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = run("", 0, 15.0);
  }
  ASSERT_EQ(one.fixes.size(), two.fixes.size());
  ASSERT_FALSE(one.fixes.empty());
  for (std::size_t i = 0; i < one.fixes.size(); ++i) {
    EXPECT_EQ(one.fixes[i].stamp, two.fixes[i].stamp);
    EXPECT_EQ(*one.fixes[i].payload, *two.fixes[i].payload) << "fix " << i;  // bit-identical doubles
  }
  ASSERT_EQ(one.stats.size(), two.stats.size());
  for (std::size_t i = 0; i < one.stats.size(); ++i) {
    EXPECT_EQ(*one.stats[i].payload, *two.stats[i].payload) << "statistics " << i;  // no wall time in it
  }
}

TEST(VisualGpsComponent, NanObservationsAreCountedAndSkipped) {
  const RunResult r = run("", 2, 20.0);
  ASSERT_FALSE(r.fixes.empty());
  // Two per local map, every local map (40 in 20 s at 2 Hz, the one at t = 0 included).
  EXPECT_EQ(r.report["observations_nonfinite"].get<std::uint64_t>(), 2 * r.report["local_maps"].get<std::uint64_t>());
  EXPECT_GE(r.report["local_maps"].get<std::uint64_t>(), 40u);
  for (const auto& s : r.fixes) {
    for (double v : s.payload->position) EXPECT_TRUE(std::isfinite(v));
  }
  EXPECT_EQ(r.fixes.back().payload->status, GpsFix::Status::kEstimate);
  EXPECT_GE(r.stats.back().payload->observations_skipped, 3u);  // 2 NaN + the robot
}

TEST(VisualGpsComponent, BadParametersAreInputErrors) {
  EXPECT_THROW(run("global_particles: 0", 0, 1.0), InputError);
  EXPECT_THROW(run("tracking_particles: 0", 0, 1.0), InputError);
  EXPECT_THROW(run("resampling: bogus", 0, 1.0), InputError);
  EXPECT_THROW(run("init: everywhere", 0, 1.0), InputError);
  EXPECT_THROW(run("area: [1, 2, 3]", 0, 1.0), InputError);
  EXPECT_THROW(run("area: [5, 1, 0, 10]", 0, 1.0), InputError);
  EXPECT_THROW(run("threshold_start: 5, threshold_end: 10", 0, 1.0), InputError);
  EXPECT_THROW(run("class_map: \"trunk\"", 0, 1.0), InputError);
  EXPECT_THROW(run("class_map: \"trunk=bush\"", 0, 1.0), InputError);  // the map has no bush
  EXPECT_THROW(run("init: gps", 0, 1.0), InputError);                 // gps input not connected
  EXPECT_THROW(run("global_search_covariance_scale: 0.5", 0, 1.0), InputError);
  EXPECT_THROW(run("pause_recovery_fraction: 1.5", 0, 1.0), InputError);
  // No map resource.
  const Scenario s = parse_scenario(scenario_text(""), "test.yaml");
  Resources empty;
  EXPECT_THROW(Board(s, registry(), &empty), InputError);
  try {
    Board b(s, registry(), &empty);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("map"), std::string::npos) << e.what();
  }
}

// A map without landmarks: the run goes on and the state says searching; no fix, no NaN. Without
// an `area` the uniform start has nowhere to search (the report says so); with one it searches.
TEST(VisualGpsComponent, AMapWithoutLandmarksStaysSearchingAndTheRunGoesOn) {
  for (const bool area : {false, true}) {
    Resources resources;
    resources.put(std::make_shared<const LandmarkMap>());
    const Scenario s = parse_scenario(scenario_text(area ? "" : "area: []", 0, 20.0), "test.yaml");
    Board board(s, registry(), &resources);
    SchedulerOptions o;
    o.duration = seconds_to_ns(20.0);
    Scheduler(board, o).run();
    const auto report = board.get("vgps").report();
    SCOPED_TRACE(report.dump());
    EXPECT_EQ(report["state"], "searching");
    EXPECT_EQ(report["map_landmarks"], 0);
    EXPECT_EQ(report["time_converged_s"], 0.0);
    EXPECT_GT(report["local_maps"].get<int>(), 30);
    EXPECT_TRUE(report["convergence_time_s"].is_null());
    if (area) {
      EXPECT_EQ(report["init"], "uniform");
      // every local map's sightings are of a class the empty map does not have: none is used
      EXPECT_EQ(report["local_maps_too_small"], report["local_maps"]);
    } else {
      EXPECT_NE(report["init"].get<std::string>().find("no landmarks"), std::string::npos);
      EXPECT_EQ(report["local_maps_waiting_for_prior"], report["local_maps"]);
    }
    for (const auto& f : static_cast<Sink<GpsFix>&>(board.get("fixes")).samples) {
      EXPECT_NE(f.payload->status, GpsFix::Status::kEstimate);
    }
  }
}

TEST(VisualGpsComponent, FilterStatisticsRoundTripsThroughJson) {
  ::vtb::FilterStatistics s;
  s.mode = "tracking";
  s.particle_count = 3000;
  s.ess = 1234.5;
  s.spread_xy_m = 0.04;
  s.kidnaps = 2;
  s.jumps = 1;
  s.state = "ambiguous";
  s.mean_nis = 1.75;
  s.rival_evidence = -3.5;
  s.modes = {{10.0, -2.0, 0.5, 0.6}, {-40.0, 7.5, -2.5, 0.375}};
  using Traits = PayloadTraits<::vtb::FilterStatistics>;
  EXPECT_EQ(Traits::from_json(Traits::to_json(s)), s);
  EXPECT_THROW((void)Traits::from_json(nlohmann::json{{"mode", 3}}), InputError);
  // A recording made before the state existed still reads: no state, no modes.
  nlohmann::json old = Traits::to_json(s);
  for (const char* key : {"state", "mean_nis", "rival_evidence", "modes"}) old.erase(key);
  const auto read = Traits::from_json(old);
  EXPECT_EQ(read.state, "");
  EXPECT_TRUE(read.modes.empty());
  EXPECT_EQ(read.particle_count, 3000U);
  old["modes"] = 3;
  EXPECT_THROW((void)Traits::from_json(old), InputError);
}

}  // namespace
}  // namespace vtb::localization
