// Tree and rock detectors on synthetic scans with known geometry: circles (trunks) and walls seen
// by a 2D laser, a sloped plane with ellipsoids and boxes seen by a 16-layer lidar.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/random.hpp"
#include "vtb/perception/circle_fit.hpp"
#include "vtb/perception/register.hpp"
#include "vtb/perception/rock_detector.hpp"
#include "vtb/perception/tree_detector.hpp"
#include "vtb/sensors/sim/mounted.hpp"

namespace vtb::perception {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Circle {
  Vec2 centre;
  double radius;
  std::uint32_t id;
};
struct Wall {
  Vec2 a, b;
};

// Distance along the ray o + t d (d unit) to a circle, if hit.
std::optional<double> hit_circle(const Vec2& o, const Vec2& d, const Circle& c) {
  const Vec2 f = o - c.centre;
  const double b = f.dot(d);
  const double disc = b * b - (f.squaredNorm() - c.radius * c.radius);
  if (disc < 0.0) return std::nullopt;
  const double t = -b - std::sqrt(disc);
  return t > 0.0 ? std::optional<double>(t) : std::nullopt;
}

std::optional<double> hit_wall(const Vec2& o, const Vec2& d, const Wall& w) {
  const Vec2 e = w.b - w.a;
  const double den = d.x() * e.y() - d.y() * e.x();
  if (std::abs(den) < 1e-12) return std::nullopt;
  const Vec2 q = w.a - o;
  const double t = (q.x() * e.y() - q.y() * e.x()) / den;
  const double s = (q.x() * d.y() - q.y() * d.x()) / den;
  if (t <= 0.0 || s < 0.0 || s > 1.0) return std::nullopt;
  return t;
}

// A 2D scan from the sensor origin (sensor frame), 1081 beams over 270° like the forest lasers.
LaserScan planar_scan(const std::vector<Circle>& circles, const std::vector<Wall>& walls, double sigma_m = 0.0,
                      RandomStream* rng = nullptr, std::size_t beams = 1081, double fov = 1.5 * kPi) {
  LaserScan s;
  s.range_min_m = 0.1F;
  s.range_max_m = 40.0F;
  s.resize(beams);
  for (std::size_t i = 0; i < beams; ++i) {
    const double az = -0.5 * fov + fov * static_cast<double>(i) / static_cast<double>(beams - 1);
    s.azimuth_rad[i] = static_cast<float>(az);
    const Vec2 d(std::cos(az), std::sin(az));
    double best = std::numeric_limits<double>::infinity();
    std::uint32_t id = 0;
    HitClass cls = HitClass::kNone;
    for (const auto& c : circles) {
      if (auto t = hit_circle(Vec2::Zero(), d, c); t && *t < best) {
        best = *t;
        id = c.id;
        cls = HitClass::kTree;
      }
    }
    for (const auto& w : walls) {
      if (auto t = hit_wall(Vec2::Zero(), d, w); t && *t < best) {
        best = *t;
        id = 0;
        cls = HitClass::kOther;
      }
    }
    if (std::isfinite(best) && best < 40.0) {
      if (rng != nullptr) best += rng->normal(0.0, sigma_m);
      s.range_m[i] = static_cast<float>(best);
      s.object_id[i] = id;
      s.hit_class[i] = cls;
      s.reflectivity[i] = 0.5F;
    }
  }
  return s;
}

const LandmarkObservation* nearest(const LandmarkObservations& obs, const Vec2& p) {
  const LandmarkObservation* best = nullptr;
  double best_d = 1e9;
  for (const auto& o : obs.landmarks) {
    const double d = (Vec2(o.x_m, o.y_m) - p).norm();
    if (d < best_d) {
      best_d = d;
      best = &o;
    }
  }
  return best;
}

TEST(CircleFit, ExactOnANearArc) {
  // Points on a quarter of a circle only.
  std::vector<Vec2> pts;
  for (int k = 0; k <= 8; ++k) {
    const double a = 0.75 * kPi + 0.5 * kPi * k / 8.0;
    pts.emplace_back(5.0 + 0.3 * std::cos(a), 1.0 + 0.3 * std::sin(a));
  }
  const Vec2 view(0.0, 0.0);
  const CircleFit fit = fit_circle(pts, 0.0, &view);
  ASSERT_TRUE(fit.ok);
  EXPECT_NEAR(fit.centre.x(), 5.0, 1e-9);
  EXPECT_NEAR(fit.centre.y(), 1.0, 1e-9);
  EXPECT_NEAR(fit.radius_m, 0.3, 1e-9);
  EXPECT_LT(fit.rms_residual_m, 1e-9);
}

TEST(CircleFit, CollinearPointsAreNotACircle) {
  const std::vector<Vec2> pts{{0, 0}, {1, 0}, {2, 0}, {3, 0}};
  EXPECT_FALSE(fit_circle_algebraic(pts).ok);
  EXPECT_FALSE(fit_circle(pts).ok);
  EXPECT_FALSE(fit_circle(std::vector<Vec2>{{0, 0}, {1, 1}}).ok);
}

TEST(TreeDetector, IdealCirclesCentreAndDiameter) {
  const std::vector<Circle> trees{{{6.0, 1.5}, 0.15, 11}, {{10.0, -4.0}, 0.25, 12}, {{-3.0, 5.0}, 0.1, 13}};
  const LaserScan scan = planar_scan(trees, {});
  TreeDetectorStats stats;
  const auto obs = detect_trees(scan, Isometry3::Identity(), TreeDetectorOptions{}, &stats);
  ASSERT_EQ(obs.landmarks.size(), 3u);
  for (const auto& t : trees) {
    const auto* o = nearest(obs, t.centre);
    ASSERT_NE(o, nullptr);
    EXPECT_LT((Vec2(o->x_m, o->y_m) - t.centre).norm(), 0.003) << t.id;  // a few mm
    EXPECT_NEAR(o->diameter_m, 2.0 * t.radius, 0.002) << t.id;
    EXPECT_EQ(o->truth_id, t.id);
    EXPECT_EQ(o->landmark_class, "tree");
    EXPECT_NEAR(o->range_m, t.centre.norm(), 0.003);
    EXPECT_NEAR(o->bearing_rad, std::atan2(t.centre.y(), t.centre.x()), 1e-3);
    // Covariance: symmetric, positive, at least the floor (0.02 m)², not absurdly small.
    EXPECT_DOUBLE_EQ(o->covariance[1], o->covariance[2]);
    EXPECT_GE(o->covariance[0], 0.02 * 0.02);
    EXPECT_GE(o->covariance[3], 0.02 * 0.02);
    EXPECT_GT(o->covariance[0] * o->covariance[3] - o->covariance[1] * o->covariance[2], 0.0);
  }
  EXPECT_EQ(stats.detections, 3u);
}

TEST(TreeDetector, NoisyCirclesStatistics) {
  // σ = 1 cm range noise, 200 scans of a 0.3 m trunk at 6 m: the centre and diameter errors stay
  // within ~1 cm without bias, and the reported σ (floored) is neither far below nor far above the
  // scatter (measured: RMSE 6.9 mm, reported 3.1 cm incl. the 2 cm floor per axis).
  RandomStream rng(1234);
  const Circle tree{{6.0, 0.8}, 0.15, 5};
  double sum_d = 0.0;
  double sum_sq_pos = 0.0;
  double sum_var_reported = 0.0;
  int n = 0;
  for (int k = 0; k < 200; ++k) {
    const LaserScan scan = planar_scan({tree}, {}, 0.01, &rng);
    const auto obs = detect_trees(scan, Isometry3::Identity(), TreeDetectorOptions{});
    const auto* o = nearest(obs, tree.centre);
    if (o == nullptr || (Vec2(o->x_m, o->y_m) - tree.centre).norm() > 0.5) continue;
    ++n;
    sum_d += o->diameter_m - 0.3;
    sum_sq_pos += (Vec2(o->x_m, o->y_m) - tree.centre).squaredNorm();
    sum_var_reported += o->covariance[0] + o->covariance[3];
  }
  EXPECT_GE(n, 190);  // detected in at least 95 % of the scans
  const double bias_d = sum_d / n;
  const double rmse_pos = std::sqrt(sum_sq_pos / n);
  const double reported = std::sqrt(sum_var_reported / n);
  EXPECT_LT(std::abs(bias_d), 0.006) << "diameter bias";  // measured -1.5 mm
  EXPECT_LT(rmse_pos, 0.012) << "centre RMSE";  // measured 6.9 mm
  EXPECT_GT(reported, 0.5 * rmse_pos) << "reported σ far below the actual scatter";
  EXPECT_LT(reported, 4.0 * rmse_pos + 0.03) << "reported σ far above the actual scatter";
}

TEST(TreeDetector, RejectsWallsAndLargeCurves) {
  const std::vector<Wall> walls{{{4.0, -3.0}, {4.0, 3.0}}, {{-2.0, 3.0}, {2.0, 6.0}}};
  const std::vector<Circle> big{{{-6.0, -6.0}, 2.0, 20}};  // a 4 m "trunk": too large
  TreeDetectorStats stats;
  const auto obs = detect_trees(planar_scan(big, walls), Isometry3::Identity(), TreeDetectorOptions{}, &stats);
  EXPECT_TRUE(obs.landmarks.empty());
  EXPECT_GT(stats.segments, 0u);
  // A trunk in front of a wall is still found, the wall is not.
  const auto obs2 = detect_trees(planar_scan({{{3.0, 0.5}, 0.2, 7}}, walls), Isometry3::Identity(), TreeDetectorOptions{});
  ASSERT_EQ(obs2.landmarks.size(), 1u);
  EXPECT_EQ(obs2.landmarks[0].truth_id, 7u);
}

TEST(TreeDetector, MountPoseMovesDetectionsIntoTheRobotFrame) {
  // The rear laser of the forest harvester: x −2.4 m, z 1.5 m, looking backwards.
  const Isometry3 T = sim::mount_transform(-2.4, 0.0, 1.5, 0.0, 0.0, kPi);
  const auto obs = detect_trees(planar_scan({{{5.0, 1.0}, 0.2, 3}}, {}), T, TreeDetectorOptions{});
  ASSERT_EQ(obs.landmarks.size(), 1u);
  EXPECT_NEAR(obs.landmarks[0].x_m, -7.4, 0.003);
  EXPECT_NEAR(obs.landmarks[0].y_m, -1.0, 0.003);
}

// ---- the component: the mount comes from the frame tree, by the scan's frame ----

/// Publishes one fixed scan of a trunk at 1 Hz in frame "rear_laser"; declares that frame's mount
/// (the forest's rear laser) unless `declare` is false.
class ScanSource final : public Component {
 public:
  explicit ScanSource(const ComponentContext& ctx) : Component(ctx) { periodic(1.0); }
  void configure() override {
    if (declare.value()) declare_frame("rear_laser", kBaseLinkFrame, sim::mount_transform(-2.4, 0.0, 1.5, 0.0, 0.0, kPi));
  }
  void tick(TimeNs now) override { scan.publish(now, planar_scan({{{5.0, 1.0}, 0.2, 3}}, {})); }
  Output<LaserScan>& scan = output<LaserScan>("scan", "a trunk", "rear_laser");
  Param<bool>& declare = param<bool>("declare", true).doc("declare the mount");
};

std::unique_ptr<Board> detector_board(bool declare) {
  static const Registry registry = [] {
    Registry r;
    register_board_types(r);
    r.add_payload<LaserScan>();
    r.add_payload<LandmarkObservations>();
    register_perception_types(r);
    r.add_component<ScanSource>("test.scan_source", ComponentKind::kSimulatedSensor, "one scan");
    return r;
  }();
  Scenario s = parse_scenario(std::string("seed: 1\nduration: 1\ncomponents:\n  - name: laser\n    type: test.scan_source\n") +
                                  "    params: {declare: " + (declare ? "true" : "false") + "}\n" +
                                  "  - name: trees\n    type: perception.laser_tree_detector\n" +
                                  "connections:\n  - laser.scan -> trees.scan\n",
                              "test.yaml");
  return std::make_unique<Board>(s, registry);
}

TEST(LaserTreeDetectorComponent, LooksTheMountUpByTheScansFrame) {
  auto board = detector_board(true);
  std::vector<Sample<LandmarkObservations>> seen;
  board->get("trees").find_output("landmarks")->add_tap([&](const OutputBase&, const AnySample& a) {
    seen.push_back(Sample<LandmarkObservations>{a.stamp, a.frame, std::static_pointer_cast<const LandmarkObservations>(a.payload)});
  });
  SchedulerOptions options;
  options.duration = seconds_to_ns(1.0);
  (void)Scheduler(*board, options).run();
  ASSERT_EQ(seen.size(), 2u);
  EXPECT_EQ(seen[0].frame.name(), "base_link");
  // Exactly what the detector gives with the mount the source declared.
  const auto expected = detect_trees(planar_scan({{{5.0, 1.0}, 0.2, 3}}, {}),
                                     sim::mount_transform(-2.4, 0.0, 1.5, 0.0, 0.0, kPi), TreeDetectorOptions{});
  EXPECT_EQ(seen[0].value(), expected);
  ASSERT_EQ(expected.landmarks.size(), 1u);
  EXPECT_NEAR(seen[1]->landmarks[0].x_m, -7.4, 0.003);
}

TEST(LaserTreeDetectorComponent, AScanInAnUnknownFrameNamesTheFramesThereAre) {
  auto board = detector_board(false);
  SchedulerOptions options;
  options.duration = seconds_to_ns(1.0);
  try {
    (void)Scheduler(*board, options).run();
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("trees"), std::string::npos) << m;
    EXPECT_NE(m.find("frame 'rear_laser' is not in the frame tree (frames: none)"), std::string::npos) << m;
  }
}

TEST(TreeDetector, BadRangesNeverCrash) {
  LaserScan scan = planar_scan({{{5.0, 0.0}, 0.2, 3}}, {{{8.0, -5.0}, {8.0, 5.0}}});
  for (std::size_t i = 0; i < scan.size(); i += 7) scan.range_m[i] = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 3; i < scan.size(); i += 11) scan.range_m[i] = -1.0F;
  for (std::size_t i = 5; i < scan.size(); i += 13) scan.range_m[i] = std::numeric_limits<float>::infinity();
  TreeDetectorStats stats;
  const auto obs = detect_trees(scan, Isometry3::Identity(), TreeDetectorOptions{}, &stats);
  EXPECT_GT(stats.invalid_ranges, 0u);
  for (const auto& o : obs.landmarks) {
    EXPECT_TRUE(std::isfinite(o.x_m) && std::isfinite(o.y_m) && std::isfinite(o.diameter_m));
  }
  LaserScan all_nan = scan;
  for (auto& r : all_nan.range_m) r = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(detect_trees(all_nan, Isometry3::Identity(), TreeDetectorOptions{}).landmarks.empty());
  EXPECT_TRUE(detect_trees(LaserScan{}, Isometry3::Identity(), TreeDetectorOptions{}).landmarks.empty());
}

TEST(TreeDetector, MajorityObjectId) {
  LaserScan s;
  s.resize(6);
  s.object_id = {0, 4, 4, 9, 0, 9};
  EXPECT_EQ(majority_object_id(s, {0, 1, 2, 3}), 4u);
  EXPECT_EQ(majority_object_id(s, {3, 4, 5, 1}), 9u);
  EXPECT_EQ(majority_object_id(s, {1, 3}), 4u);  // tie: the smaller id
  EXPECT_EQ(majority_object_id(s, {0, 4}), 0u);
}

TEST(TreeDetector, BadConfigIsAnInputError) {
  TreeDetectorOptions c;
  c.min_points = 2;
  EXPECT_THROW(c.validate(), InputError);
  c = {};
  c.min_diameter_m = 0.5;
  c.max_diameter_m = 0.4;
  EXPECT_THROW(c.validate(), InputError);
  c = {};
  c.jump_m = 0.0;
  EXPECT_THROW(c.validate(), InputError);
  EXPECT_NO_THROW(TreeDetectorOptions{}.validate());

  LaserTreeDetector d(ComponentContext{"trees", "perception.laser_tree_detector", 1, nullptr});
  d.find_param("min_diameter_m")->set_json(0.9);
  d.find_param("max_diameter_m")->set_json(0.5);
  EXPECT_THROW(d.configure(), InputError);
}

// ---- rock detector ----

struct Ellipsoid {
  Vec3 centre;
  Vec3 semi_axes;
  std::uint32_t id;
};
struct Box {
  Vec3 lo, hi;
  std::uint32_t id;
};

// The ground: z = a + b x + c y in the robot frame.
struct Plane {
  double a = 0.0, b = 0.1, c = -0.05;
  [[nodiscard]] double z(double x, double y) const { return a + b * x + c * y; }
};

std::optional<double> hit_plane(const Vec3& o, const Vec3& d, const Plane& p) {
  // o.z + t d.z = a + b (o.x + t d.x) + c (o.y + t d.y)
  const double den = d.z() - p.b * d.x() - p.c * d.y();
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double t = (p.z(o.x(), o.y()) - o.z()) / den;
  return t > 0.0 ? std::optional<double>(t) : std::nullopt;
}

std::optional<double> hit_ellipsoid(const Vec3& o, const Vec3& d, const Ellipsoid& e) {
  const Vec3 oo = (o - e.centre).cwiseQuotient(e.semi_axes);
  const Vec3 dd = d.cwiseQuotient(e.semi_axes);
  const double A = dd.squaredNorm();
  const double B = 2.0 * oo.dot(dd);
  const double C = oo.squaredNorm() - 1.0;
  const double disc = B * B - 4.0 * A * C;
  if (disc < 0.0) return std::nullopt;
  const double t = (-B - std::sqrt(disc)) / (2.0 * A);
  return t > 0.0 ? std::optional<double>(t) : std::nullopt;
}

std::optional<double> hit_box(const Vec3& o, const Vec3& d, const Box& b) {
  double t0 = 0.0;
  double t1 = 1e9;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < b.lo[k] || o[k] > b.hi[k]) return std::nullopt;
      continue;
    }
    double ta = (b.lo[k] - o[k]) / d[k];
    double tb = (b.hi[k] - o[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return std::nullopt;
  }
  return t0 > 0.0 ? std::optional<double>(t0) : std::nullopt;
}

// A 16-layer, 900-column lidar at (0, 0, h) over the robot frame, like the Mars rover's.
LaserScan lidar_scan(const Plane& ground, const std::vector<Ellipsoid>& ellipsoids, const std::vector<Box>& boxes,
                     double height_m) {
  LaserScan s;
  s.range_min_m = 0.5F;
  s.range_max_m = 100.0F;
  const std::size_t columns = 900;
  const std::size_t layers = 16;
  s.resize(columns * layers);
  const Vec3 o(0.0, 0.0, height_m);
  for (std::size_t c = 0; c < columns; ++c) {
    const double az = -kPi + 2.0 * kPi * static_cast<double>(c) / static_cast<double>(columns);
    for (std::size_t l = 0; l < layers; ++l) {
      const double el = -0.2618 + 0.5236 * static_cast<double>(l) / static_cast<double>(layers - 1);
      const std::size_t i = c * layers + l;
      s.azimuth_rad[i] = static_cast<float>(az);
      s.elevation_rad[i] = static_cast<float>(el);
      const Vec3 d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      double best = std::numeric_limits<double>::infinity();
      std::uint32_t id = 0;
      HitClass cls = HitClass::kNone;
      if (auto t = hit_plane(o, d, ground)) {
        best = *t;
        cls = HitClass::kGround;
      }
      for (const auto& e : ellipsoids) {
        if (auto t = hit_ellipsoid(o, d, e); t && *t < best) {
          best = *t;
          id = e.id;
          cls = HitClass::kRock;
        }
      }
      for (const auto& b : boxes) {
        if (auto t = hit_box(o, d, b); t && *t < best) {
          best = *t;
          id = b.id;
          cls = HitClass::kRock;
        }
      }
      if (best < 100.0) {
        s.range_m[i] = static_cast<float>(best);
        s.object_id[i] = id;
        s.hit_class[i] = cls;
      }
    }
  }
  return s;
}

TEST(RockDetector, SlopedPlaneWithEllipsoidsAndBoxes) {
  const Plane ground;  // rises 10 % ahead, falls 5 % to the left
  const double h = 1.6;
  const std::vector<Ellipsoid> rocks{
      {{8.0, 2.0, ground.z(8.0, 2.0) + 0.1}, {0.45, 0.35, 0.3}, 1},    // ~0.8 m across, 0.4 m high
      {{-9.0, -3.0, ground.z(-9.0, -3.0) + 0.05}, {0.6, 0.6, 0.35}, 2},  // 1.2 m, behind the rover
      {{3.0, -8.0, ground.z(3.0, -8.0)}, {0.3, 0.3, 0.3}, 3}};       // 0.6 m, half buried
  const std::vector<Box> boxes{{{6.5, -5.5, ground.z(7.0, -5.0) - 0.2}, {7.5, -4.5, ground.z(7.0, -5.0) + 0.5}, 4}};
  const LaserScan scan = lidar_scan(ground, rocks, boxes, h);
  RockDetectorStats stats;
  const auto obs = detect_rocks(scan, sim::mount_transform(0.0, 0.0, h, 0.0, 0.0, 0.0), RockDetectorOptions{}, &stats);
  EXPECT_EQ(obs.landmarks.size(), 4u) << "obstacle points " << stats.obstacle_points << ", clusters " << stats.clusters;
  struct Expect {
    Vec2 centre;
    double diameter;
    std::uint32_t id;
  };
  const std::vector<Expect> expected{{{8.0, 2.0}, 0.8, 1}, {{-9.0, -3.0}, 1.2, 2}, {{3.0, -8.0}, 0.6, 3},
                                     {{7.0, -5.0}, 1.2, 4}};  // a 1 m square: 1 to 1.41 m across
  for (const auto& e : expected) {
    const auto* o = nearest(obs, e.centre);
    ASSERT_NE(o, nullptr);
    EXPECT_LT((Vec2(o->x_m, o->y_m) - e.centre).norm(), 0.3) << e.id;
    EXPECT_NEAR(o->diameter_m, e.diameter, 0.35) << e.id;
    EXPECT_EQ(o->truth_id, e.id);
    EXPECT_EQ(o->landmark_class, "rock");
  }
  // The slope alone makes no rocks.
  const auto empty = detect_rocks(lidar_scan(ground, {}, {}, h), sim::mount_transform(0.0, 0.0, h, 0.0, 0.0, 0.0),
                                  RockDetectorOptions{});
  EXPECT_TRUE(empty.landmarks.empty());
}

TEST(RockDetector, TiltedMountIsUndone) {
  // The lidar pitched 0.1 rad down and rolled: the level ground stays ground, the rock is found.
  const Plane level{0.0, 0.0, 0.0};
  const Isometry3 T = sim::mount_transform(0.5, 0.2, 1.6, 0.03, 0.1, 0.0);
  const Ellipsoid rock{{9.0, 1.0, 0.1}, {0.4, 0.4, 0.3}, 8};
  // Cast in the robot frame, then express the scan in the tilted sensor frame.
  LaserScan s;
  const std::size_t columns = 900;
  const std::size_t layers = 16;
  s.resize(columns * layers);
  for (std::size_t c = 0; c < columns; ++c) {
    for (std::size_t l = 0; l < layers; ++l) {
      const double az = -kPi + 2.0 * kPi * static_cast<double>(c) / static_cast<double>(columns);
      const double el = -0.2618 + 0.5236 * static_cast<double>(l) / static_cast<double>(layers - 1);
      const std::size_t i = c * layers + l;
      s.azimuth_rad[i] = static_cast<float>(az);
      s.elevation_rad[i] = static_cast<float>(el);
      const Vec3 d = T.linear() * Vec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Vec3 o = T.translation();
      double best = std::numeric_limits<double>::infinity();
      std::uint32_t id = 0;
      if (auto t = hit_plane(o, d, level)) best = *t;
      if (auto t = hit_ellipsoid(o, d, rock); t && *t < best) {
        best = *t;
        id = rock.id;
      }
      if (best < 100.0) {
        s.range_m[i] = static_cast<float>(best);
        s.object_id[i] = id;
      }
    }
  }
  const auto obs = detect_rocks(s, T, RockDetectorOptions{});
  ASSERT_EQ(obs.landmarks.size(), 1u);
  EXPECT_LT((Vec2(obs.landmarks[0].x_m, obs.landmarks[0].y_m) - Vec2(9.0, 1.0)).norm(), 0.3);
  EXPECT_EQ(obs.landmarks[0].truth_id, 8u);
}

TEST(RockDetector, BadRangesAndConfig) {
  LaserScan s = lidar_scan(Plane{}, {{{8.0, 0.0, 0.9}, {0.4, 0.4, 0.3}, 1}}, {}, 1.6);
  for (std::size_t i = 0; i < s.size(); i += 5) s.range_m[i] = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 1; i < s.size(); i += 9) s.range_m[i] = -3.0F;
  RockDetectorStats stats;
  const auto obs = detect_rocks(s, sim::mount_transform(0, 0, 1.6, 0, 0, 0), RockDetectorOptions{}, &stats);
  EXPECT_GT(stats.invalid_ranges, 0u);
  for (const auto& o : obs.landmarks) EXPECT_TRUE(std::isfinite(o.x_m) && std::isfinite(o.diameter_m));
  EXPECT_TRUE(detect_rocks(LaserScan{}, Isometry3::Identity(), RockDetectorOptions{}).landmarks.empty());

  RockDetectorOptions c;
  c.ground_radius_m = 0.1;  // smaller than the cell
  EXPECT_THROW(c.validate(), InputError);
  c = {};
  c.min_height_m = 2.0;
  c.max_height_m = 1.0;
  EXPECT_THROW(c.validate(), InputError);
  LaserRockDetector d(ComponentContext{"rocks", "perception.laser_rock_detector", 1, nullptr});
  d.find_param("min_diameter_m")->set_json(5.0);
  EXPECT_THROW(d.configure(), InputError);
}

}  // namespace
}  // namespace vtb::perception
