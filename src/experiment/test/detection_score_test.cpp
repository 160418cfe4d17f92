// The detection scorer on hand-made frames: precision, recall and errors computed by hand.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "vtb/board/resources.hpp"
#include "vtb/core/error.hpp"
#include "vtb/experiment/detection_score.hpp"

namespace vtb::experiment {
namespace {

world::Landmark lm(std::uint32_t id, world::ObjectClass cls, double x, double y, double d) {
  world::Landmark l;
  l.id = id;
  l.cls = cls;
  l.position = Vec3(x, y, 0.0);
  l.diameter_m = d;
  return l;
}

LandmarkObservation det(const std::string& cls, double x, double y, double d, std::uint32_t truth_id = 0) {
  LandmarkObservation o;
  o.landmark_class = cls;
  o.x_m = x;
  o.y_m = y;
  o.diameter_m = d;
  o.truth_id = truth_id;
  return o;
}

Isometry3 planar(double x, double y, double yaw) {
  Isometry3 T = Isometry3::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  T.translation() = Vec3(x, y, 0.0);
  return T;
}

world::LandmarkCatalogue catalogue() {
  using C = world::ObjectClass;
  return world::LandmarkCatalogue({lm(1, C::tree, 10.0, 5.0, 0.3), lm(2, C::tree, 10.0, 8.0, 0.4),
                                   lm(3, C::tree, 14.0, 5.0, 0.2), lm(4, C::tree, 10.0, 40.0, 0.3),
                                   lm(5, C::rock, 12.0, 5.0, 1.0), lm(6, C::tree, 8.0, 5.0, 0.05)});
}

TEST(DetectionScorer, HandMadeFrame) {
  DetectionScoreOptions config;  // trees, gate 1 m, max range 30 m, no size limit
  config.min_diameter_m = 0.1;  // tree 6 (5 cm) is never visible
  DetectionScorer scorer(catalogue(), config);
  // The robot at (10, 0) looking north (+y): robot x = world +y, robot y = world −x.
  LandmarkObservations obs;
  obs.landmarks = {
      det("tree", 5.1, 0.0, 0.32, 1),   // tree 1 at 0.1 m: TP, position error 0.1, diameter error 0.02
      det("tree", 5.0, 0.3, 0.30, 1),   // also near tree 1 (0.3 m) but 1 is taken; tree 2 is 3.0 m away: FP
      det("tree", 8.0, -0.2, 0.36, 99), // tree 2 at 0.2 m, wrong truth_id: TP (position decides)
      det("tree", 5.0, 2.0, 0.05, 6),   // tree 6 at 0: matched, but not visible (too small): ignored
      det("tree", 20.0, 0.0, 0.3, 4),   // truth_id says 4, but it is 20 m from tree 4: FP
      det("rock", 5.0, -2.0, 1.0),      // not a scored class
      det("tree", std::numeric_limits<double>::quiet_NaN(), 0.0, 0.3),  // invalid: skipped
  };
  scorer.add_frame(obs, planar(10.0, 0.0, M_PI / 2.0), nullptr);
  // Visible: trees 1, 2, 3 (within 30 m, >= 0.1 m); tree 4 is 40 m away, tree 6 too small.
  const ClassScore& s = scorer.scores().at("tree");
  EXPECT_EQ(s.true_positives, 2u);
  EXPECT_EQ(s.false_positives, 2u);
  EXPECT_EQ(s.false_negatives, 1u);  // tree 3
  EXPECT_EQ(s.ignored, 1u);
  EXPECT_EQ(s.truth_id_agree, 1u);
  EXPECT_DOUBLE_EQ(*s.precision(), 0.5);
  EXPECT_DOUBLE_EQ(*s.recall(), 2.0 / 3.0);
  EXPECT_NEAR(*s.position_rmse_m(), std::sqrt((0.1 * 0.1 + 0.2 * 0.2) / 2.0), 1e-9);
  EXPECT_NEAR(*s.diameter_rmse_m(), std::sqrt((0.02 * 0.02 + 0.04 * 0.04) / 2.0), 1e-9);
  EXPECT_EQ(scorer.unscored_detections(), 1u);
  EXPECT_EQ(scorer.invalid_detections(), 1u);

  // A second frame without detections: the three visible trees are misses.
  scorer.add_frame({}, planar(10.0, 0.0, M_PI / 2.0), nullptr);
  EXPECT_EQ(s.false_negatives, 4u);
  EXPECT_DOUBLE_EQ(*s.recall(), 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(*s.precision(), 0.5);

  const auto r = scorer.report("det");
  EXPECT_DOUBLE_EQ(r["metrics"]["det_precision_tree"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(r["metrics"]["det_recall_tree"].get<double>(), 2.0 / 6.0);
  EXPECT_TRUE(r["metrics"].contains("det_position_rmse_tree_m"));
  EXPECT_TRUE(r["metrics"].contains("det_diameter_rmse_tree_m"));
  EXPECT_EQ(r["classes"]["tree"]["false_negatives"], 4);
  EXPECT_EQ(r["frames"], 2);
}

TEST(DetectionScorer, IdealScanDecidesVisibility) {
  DetectionScoreOptions config;
  config.classes = {"tree", "rock"};
  config.min_beams = 3;
  DetectionScorer scorer(catalogue(), config);
  LaserScan scan;
  scan.resize(10);
  scan.object_id = {1, 1, 1, 2, 2, 0, 5, 5, 5, 5};  // tree 1: 3 beams, tree 2: 2 beams, rock 5: 4 beams
  LandmarkObservations obs;
  obs.landmarks = {det("tree", 5.0, 0.0, 0.3), det("tree", 8.0, 0.0, 0.4), det("rock", 5.0, -2.1, 0.9)};
  const Isometry3 T_base_sensor = Isometry3::Identity();
  const IdealScan ideal{scan, T_base_sensor};
  scorer.add_frame(obs, planar(10.0, 0.0, M_PI / 2.0), &ideal);
  const ClassScore& t = scorer.scores().at("tree");
  const ClassScore& r = scorer.scores().at("rock");
  EXPECT_EQ(t.true_positives, 1u);  // tree 1
  EXPECT_EQ(t.ignored, 1u);         // tree 2: found, but only 2 beams hit it
  EXPECT_EQ(t.false_negatives, 0u); // tree 3 was not in the scan
  EXPECT_EQ(r.true_positives, 1u);
  EXPECT_NEAR(*r.position_rmse_m(), 0.1, 1e-9);
  // A rock detection near a tree is not a tree: class matters.
  LandmarkObservations wrong;
  wrong.landmarks = {det("rock", 5.0, 0.0, 0.3)};
  scorer.add_frame(wrong, planar(10.0, 0.0, M_PI / 2.0), &ideal);
  EXPECT_EQ(r.false_positives, 1u);
  EXPECT_EQ(r.false_negatives, 1u);
  EXPECT_EQ(t.false_negatives, 1u);
}

TEST(DetectionScorer, HitsAtTheFootOfARockDoNotMakeItVisible) {
  DetectionScoreOptions config;
  config.classes = {"rock"};
  config.min_beams = 3;
  config.min_hit_height_m = 0.1;
  DetectionScorer scorer(catalogue(), config);
  Isometry3 T_base_sensor = Isometry3::Identity();
  T_base_sensor.translation() = Vec3(0.0, 0.0, 1.0);  // the laser 1 m above the base
  // Beams straight ahead, 5 m long: hit heights 1 + 5 sin(el) above the rock's base (z = 0).
  auto beam_scan = [](int high, int low) {
    LaserScan s;
    s.resize(static_cast<std::size_t>(high + low));
    for (int i = 0; i < high + low; ++i) {
      const auto k = static_cast<std::size_t>(i);
      s.range_m[k] = 5.0F;
      s.elevation_rad[k] = static_cast<float>(std::asin(((i < high ? 0.3 : 0.05) - 1.0) / 5.0));
      s.object_id[k] = 5;
    }
    return s;
  };
  const LaserScan foot = beam_scan(2, 6);  // 8 beams on rock 5, only 2 of them 0.1 m up
  const IdealScan at_foot{foot, T_base_sensor};
  scorer.add_frame({}, planar(10.0, 0.0, M_PI / 2.0), &at_foot);
  EXPECT_EQ(scorer.scores().at("rock").false_negatives, 0u);
  const LaserScan face = beam_scan(3, 0);
  const IdealScan on_face{face, T_base_sensor};
  scorer.add_frame({}, planar(10.0, 0.0, M_PI / 2.0), &on_face);
  EXPECT_EQ(scorer.scores().at("rock").false_negatives, 1u);
}

TEST(DetectionScorer, ScanHeightPlacesDetectionsAtTheSensorsHeight) {
  // The base at (10, 0) looking north, rolled by 0.2 rad (left side up): a point 1.5 m above the
  // base is 1.5 sin(0.2) = 0.298 m to the robot's right (world +x) of the base-plane point.
  Isometry3 T_world_base = planar(10.0, 0.0, M_PI / 2.0);
  T_world_base.linear() = T_world_base.linear() * Eigen::AngleAxisd(0.2, Vec3::UnitX()).toRotationMatrix();
  LandmarkObservations obs;
  obs.landmarks = {det("tree", 5.0, 0.0, 0.3)};  // tree 1 lies at (10, 5): straight ahead
  LaserScan scan;
  scan.resize(3);
  scan.object_id = {1, 1, 1};
  Isometry3 T_base_sensor = Isometry3::Identity();
  T_base_sensor.translation() = Vec3(0.0, 0.0, 1.5);
  const IdealScan ideal{scan, T_base_sensor};
  DetectionScoreOptions config;
  DetectionScorer on_base(catalogue(), config);
  on_base.add_frame(obs, T_world_base, &ideal);
  EXPECT_NEAR(*on_base.scores().at("tree").position_rmse_m(), 0.0, 1e-12);
  config.detection_height = DetectionHeight::kScan;
  DetectionScorer at_scan(catalogue(), config);
  at_scan.add_frame(obs, T_world_base, &ideal);
  EXPECT_NEAR(*at_scan.scores().at("tree").position_rmse_m(), 1.5 * std::sin(0.2), 1e-12);
  // Without the ideal scan there is no sensor height.
  EXPECT_THROW(at_scan.add_frame(obs, T_world_base, nullptr), InputError);
  EXPECT_EQ(parse_detection_height("scan"), DetectionHeight::kScan);
  EXPECT_THROW((void)parse_detection_height("laser"), InputError);
}

TEST(DetectionScorer, UndefinedValuesAreNull) {
  DetectionScorer scorer(catalogue(), DetectionScoreOptions{});
  const auto r = scorer.report("x");
  EXPECT_TRUE(r["metrics"]["x_precision_tree"].is_null());
  EXPECT_TRUE(r["metrics"]["x_recall_tree"].is_null());
}

TEST(DetectionScorer, BadConfigIsAnInputError) {
  DetectionScoreOptions c;
  c.classes = {"tree", "boulder"};
  EXPECT_THROW(DetectionScorer(catalogue(), c), InputError);
  c = {};
  c.classes = {};
  EXPECT_THROW(c.validate(), InputError);
  c = {};
  c.gate_m = 0.0;
  EXPECT_THROW(c.validate(), InputError);
  // Without a world the component cannot score.
  DetectionScore d(ComponentContext{"score", "experiment.detection_score", 1, nullptr});
  EXPECT_THROW(d.configure(), InputError);
}

TEST(DetectionScorer, RangeBandsSplitTheSameCounts) {
  // The frame of HandMadeFrame with bands to 6 m, 10 m and beyond (to 30 m). From the robot at
  // (10, 0): tree 1 at 5 m (TP), tree 2 at 8 m (TP), tree 3 at 6.4 m (miss), the false
  // detections at 5.0 m and 20 m.
  DetectionScoreOptions config;
  config.min_diameter_m = 0.1;
  config.range_bands_m = {6.0, 10.0};
  DetectionScorer scorer(catalogue(), config);
  LandmarkObservations obs;
  obs.landmarks = {det("tree", 5.1, 0.0, 0.32, 1), det("tree", 5.0, 0.3, 0.30, 1), det("tree", 8.0, -0.2, 0.36, 99),
                   det("tree", 5.0, 2.0, 0.05, 6), det("tree", 20.0, 0.0, 0.3, 4)};
  scorer.add_frame(obs, planar(10.0, 0.0, M_PI / 2.0), nullptr);
  const std::vector<ClassScore>& b = scorer.band_scores().at("tree");
  ASSERT_EQ(b.size(), 3U);
  EXPECT_EQ(b[0].true_positives, 1U);   // tree 1
  EXPECT_EQ(b[0].false_positives, 1U);  // (5.0, 0.3) is 5.0 m away
  EXPECT_EQ(b[1].true_positives, 1U);   // tree 2
  EXPECT_EQ(b[1].false_negatives, 1U);  // tree 3
  EXPECT_EQ(b[2].false_positives, 1U);  // 20 m
  EXPECT_NEAR(*b[1].position_rmse_m(), 0.2, 1e-9);
  const ClassScore& all = scorer.scores().at("tree");
  EXPECT_EQ(b[0].true_positives + b[1].true_positives + b[2].true_positives, all.true_positives);
  EXPECT_EQ(b[0].false_positives + b[1].false_positives + b[2].false_positives, all.false_positives);
  const auto r = scorer.report("det");
  ASSERT_EQ(r["classes"]["tree"]["range_bands"].size(), 3U);
  EXPECT_DOUBLE_EQ(r["classes"]["tree"]["range_bands"][2]["from_m"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(r["classes"]["tree"]["range_bands"][2]["to_m"].get<double>(), 30.0);
  EXPECT_DOUBLE_EQ(r["classes"]["tree"]["range_bands"][1]["recall"].get<double>(), 0.5);
  EXPECT_FALSE(DetectionScorer(catalogue(), DetectionScoreOptions{}).report("x")["classes"]["tree"].contains("range_bands"));
  DetectionScoreOptions bad = config;
  bad.range_bands_m = {10.0, 6.0};
  EXPECT_THROW(bad.validate(), InputError);
  bad.range_bands_m = {40.0};
  EXPECT_THROW(bad.validate(), InputError);
}

}  // namespace
}  // namespace vtb::experiment
