// sim.stereo_camera -> perception.stereo_disparity on a board: the pair rectified from the images
// and the frame tree (distortion on), and the depth it gives against the simulated ground.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/errors/register.hpp"
#include "vtb/perception/register.hpp"
#include "vtb/perception/stereo_disparity.hpp"
#include "vtb/sensors/landmarks.hpp"
#include "vtb/robot/register.hpp"
#include "vtb/robot/rover_component.hpp"
#include "vtb/sensors/types.hpp"
#include "vtb/world/world.hpp"

namespace vtb::perception {
namespace {

/// The rover base at the world origin.
class OriginPose final : public Component {
 public:
  explicit OriginPose(const ComponentContext& ctx) : Component(ctx) { periodic(2.0); }
  void tick(TimeNs now) override { out_.publish(now, robot::to_pose3d(Isometry3::Identity())); }

 private:
  Output<Pose3DWithCovariance>& out_ = output<Pose3DWithCovariance>("truth", "pose", "world");
};

struct Pipeline {
  Resources resources;
  std::unique_ptr<Board> board;
  std::optional<Sample<Image>> depth;
};

/// What stands on the flat ground, and what runs on the disparity.
struct Scene {
  std::vector<world::CylinderObject> trees;
  std::vector<world::BlobShape> rocks;  // ids 100, 101, ...
  std::string detector;                 // "" or a component type; its name is "detector"
  std::string detector_params = "{}";  // flow style
  bool error_models = false;            // shot/read noise, defocus blur and JPEG on both images
  std::string disparity_params;
};

Scene tree_scene(std::vector<world::CylinderObject> trees, bool error_models = false) {
  Scene s;
  s.trees = std::move(trees);
  s.detector = "perception.stereo_tree_detector";
  s.error_models = error_models;
  return s;
}

// f = 773 px for the mast camera below, B = 0.3 m: 128 disparities reach down to 1.8 m (its bottom
// row sees the ground at 2.7 m).
Scene rock_scene(std::vector<world::BlobShape> rocks, bool error_models) {
  Scene s;
  s.rocks = std::move(rocks);
  s.detector = "perception.stereo_rock_detector";
  s.error_models = error_models;
  s.disparity_params = "num_disparities: 128";
  return s;
}

std::unique_ptr<Pipeline> pipeline(const std::string& camera_params, const Scene& scene = {}) {
  static const Registry registry = [] {
    Registry r;
    register_board_types(r);
    register_robot_types(r);
    register_sensor_types(r);
    register_perception_types(r);
    register_error_models(r);
    r.add_component<OriginPose>("test.origin_pose", ComponentKind::kUtility, "the origin");
    return r;
  }();
  auto p = std::make_unique<Pipeline>();
  world::WorldContent content;
  content.heightfield = world::Heightfield(-40.0, -40.0, 0.5, 0.5, 161, 161, 0.0F);
  content.materials.add(world::Material{"ground", 0.3, 0.3});
  const world::MaterialId bark = content.materials.add(world::Material{"bark", 0.25, 0.5});
  const world::MaterialId stone = content.materials.add(world::Material{"rock", 0.2, 0.6});
  for (std::size_t k = 0; k < scene.rocks.size(); ++k) {
    const auto id = static_cast<std::uint32_t>(100 + k);
    const world::BlobShape& r = scene.rocks[k];
    content.objects.add_blob(id, world::ObjectClass::rock, stone, r);
    content.catalogue.add({id, world::ObjectClass::rock, Vec3(r.centre.x(), r.centre.y(), 0.0), 2.0 * r.semi_axes.x(),
                           r.centre.z() + r.semi_axes.z(), 0.0});
  }
  for (world::CylinderObject tree : scene.trees) {
    tree.material = bark;
    content.objects.add_cylinder(tree);
    content.catalogue.add({tree.id, world::ObjectClass::tree, Vec3(tree.axis_xy.x(), tree.axis_xy.y(), 0.0),
                           2.0 * tree.radius_base, tree.z_top, 0.0});
  }
  p->resources.put(std::make_shared<const world::World>(std::move(content)));
  std::string yaml =
      "seed: 3\nduration: 1\ncomponents:\n  - name: pose\n    type: test.origin_pose\n"
      "  - name: cam\n    type: sim.stereo_camera\n    params: {" + camera_params + "}\n"
      "  - name: stereo\n    type: perception.stereo_disparity\n    params: {" + scene.disparity_params + "}\n";
  std::string connections = "connections:\n  - pose.truth -> cam.truth\n";
  if (scene.error_models) {
    for (const std::string side : {"left", "right"}) {
      yaml += "  - name: " + side + "_noise\n    type: error.image_noise\n"
              "    params: {full_well_electrons: 10000, read_sigma_electrons: 20}\n"
              "  - name: " + side + "_blur\n    type: error.blur\n    params: {defocus_radius_px: 0.7}\n"
              "  - name: " + side + "_jpeg\n    type: error.jpeg\n    params: {quality: 90}\n";
      connections += "  - cam." + side + " -> " + side + "_noise.in\n  - " + side + "_noise.out -> " + side +
                     "_blur.in\n  - " + side + "_blur.out -> " + side + "_jpeg.in\n  - " + side + "_jpeg.out -> stereo." +
                     side + "\n";
    }
  } else {
    connections += "  - cam.left -> stereo.left\n  - cam.right -> stereo.right\n";
  }
  if (!scene.detector.empty()) {
    yaml += "  - name: detector\n    type: " + scene.detector + "\n    params: " + scene.detector_params + "\n";
    connections += "  - stereo.disparity -> detector.disparity\n  - stereo.depth -> detector.depth\n"
                   "  - stereo.valid -> detector.valid\n"
                   "  - cam.object_id -> detector.object_id\n";
  }
  yaml += connections;
  p->board = std::make_unique<Board>(parse_scenario(yaml, "pipeline.yaml"), registry, &p->resources);
  SchedulerOptions options;
  options.duration = 0;
  (void)Scheduler(*p->board, options).run();
  const auto any = p->board->get("stereo").find_output("depth")->latest_any();
  if (any) p->depth = Sample<Image>{any->stamp, any->frame, std::static_pointer_cast<const Image>(any->payload)};
  return p;
}

/// Heights above the flat ground (z = 0) of the points the depth image gives, within `max_depth_m`.
std::vector<double> ground_heights(const Pipeline& p, double max_depth_m) {
  const auto& stage = dynamic_cast<const StereoDisparity&>(p.board->get("stereo"));
  const Image& depth = p.depth->value();
  // Rectified camera -> raw left optical frame (R1 rotates raw into rectified) -> world.
  cv::Mat R1 = stage.rectifier()->R1();
  Mat3 R_raw_rect;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) R_raw_rect(i, j) = R1.at<double>(j, i);
  }
  const Isometry3 T_world_optical = p.board->frames().lookup("base_link", "cam_optical");
  std::vector<double> heights;
  for (std::uint32_t v = 0; v < depth.height; ++v) {
    for (std::uint32_t u = 0; u < depth.width; ++u) {
      const double z = depth.depth_at(u, v);
      if (!(z > 0.0) || z > max_depth_m) continue;
      const Vec3 rect((u - depth.cx_px) / depth.fx_px * z, (v - depth.cy_px) / depth.fy_px * z, z);
      heights.push_back((T_world_optical * (R_raw_rect * rect)).z());
    }
  }
  return heights;
}

double quantile_abs(std::vector<double> v, double q) {
  for (double& x : v) x = std::abs(x);
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

TEST(StereoPipeline, RectifiesFromTheFrameTreeAndFindsTheGround) {
  // A navigation camera 1.5 m up, pitched 0.35 rad down, with barrel distortion.
  auto p = pipeline("width_px: 320, height_px: 240, hfov_rad: 0.9, baseline_m: 0.3, z_m: 1.5, pitch_rad: 0.35, "
                    "k1: -0.15, k2: 0.02");
  ASSERT_TRUE(p->depth.has_value());
  const auto& stage = dynamic_cast<const StereoDisparity&>(p->board->get("stereo"));
  ASSERT_TRUE(stage.rectifier().has_value()) << "rectified from the images and the frame tree";
  EXPECT_NEAR(stage.baseline_m(), 0.3, 1e-9);
  const std::vector<double> h = ground_heights(*p, 10.0);
  ASSERT_GT(h.size(), 0.5 * 320 * 240 * 0.6);  // the ground fills the lower ~60 % of the view
  // Depth error grows as z^2 / (f B) per px of disparity error: f = 331 px, B = 0.3 m, so 1/16 px
  // is 6 mm in depth at 3 m and 6 cm at 10 m. Measured: heights within 1.4 cm (median) and
  // 4.6 cm (90 %) of the ground up to 10 m; 1.2 / 3.1 cm up to 5 m.
  EXPECT_LT(quantile_abs(h, 0.5), 0.02);
  EXPECT_LT(quantile_abs(h, 0.9), 0.06);
}

TEST(StereoPipeline, WithoutTextureTheGroundCannotBeMatched) {
  // The same view on plain materials: a uniform ground has nothing to match, so few pixels are.
  auto p = pipeline("width_px: 320, height_px: 240, hfov_rad: 0.9, baseline_m: 0.3, z_m: 1.5, pitch_rad: 0.35, "
                    "texture_contrast: 0");
  const auto valid = p->board->get("stereo").report()["valid_fraction"].get<double>();
  EXPECT_LT(valid, 0.3);
  auto textured = pipeline("width_px: 320, height_px: 240, hfov_rad: 0.9, baseline_m: 0.3, z_m: 1.5, pitch_rad: 0.35");
  EXPECT_GT(textured->board->get("stereo").report()["valid_fraction"].get<double>(), 0.5);
}

LandmarkObservations found_by_detector(const Pipeline& p) {
  const auto any = p.board->get("detector").find_output("landmarks")->latest_any();
  if (!any) return {};
  return *std::static_pointer_cast<const LandmarkObservations>(any->payload);
}

world::CylinderObject trunk(std::uint32_t id, double x, double y, double radius) {
  world::CylinderObject c;
  c.id = id;
  c.axis_xy = Vec2(x, y);
  c.z_base = -0.5;
  c.z_top = 12.0;
  c.radius_base = c.radius_top = radius;
  return c;
}

// A navigation camera without distortion (the detector takes the rectification as the identity),
// 1.5 m up, slightly pitched down.
const std::string kForestCamera =
    "width_px: 640, height_px: 480, hfov_rad: 1.2, baseline_m: 0.3, z_m: 1.5, pitch_rad: 0.1, x_m: 0.5";

TEST(StereoTreeDetector, FindsASingleTrunkWhereItStands) {
  // A 0.4 m trunk 7 m ahead and 1.5 m to the left of the base (the camera is at x = 0.5 m).
  auto p = pipeline(kForestCamera, tree_scene({trunk(5, 7.0, 1.5, 0.2)}));
  const LandmarkObservations found = found_by_detector(*p);
  ASSERT_EQ(found.landmarks.size(), 1U) << p->board->get("detector").report().dump();
  const LandmarkObservation& t = found.landmarks[0];
  EXPECT_EQ(t.landmark_class, "tree");
  EXPECT_EQ(t.truth_id, 5U);
  // Measured: (7.15, 1.54), diameter 0.44 m. SGBM puts this textured trunk 0.2-0.3 px of
  // disparity too far (1 %, 6 cm at 6.3 m; more with larger blocks); the silhouette is a few px
  // wider than the trunk even after edge_fattening_px.
  EXPECT_NEAR(t.x_m, 7.0, 0.2);
  EXPECT_NEAR(t.y_m, 1.5, 0.1);
  EXPECT_NEAR(t.diameter_m, 0.4, 0.08);
  // The covariance: range σ = z² σ_d / (f B) (z 6.3 m, f 373 px, B 0.3 m: 9 cm), larger along the
  // line of sight than across it.
  const Eigen::Matrix2d C = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(t.covariance.data());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(C);
  EXPECT_NEAR(std::sqrt(eig.eigenvalues()(1)), 0.09, 0.03);
  EXPECT_LT(eig.eigenvalues()(0), 0.5 * eig.eigenvalues()(1));
}

TEST(StereoTreeDetector, FindsSeveralTrunksAndNoneOnBareGround) {
  auto p = pipeline(kForestCamera, tree_scene({trunk(11, 5.0, -1.0, 0.15), trunk(12, 9.0, 2.0, 0.25), trunk(13, 12.0, -3.0, 0.3)}));
  const LandmarkObservations found = found_by_detector(*p);
  ASSERT_EQ(found.landmarks.size(), 3U) << p->board->get("detector").report().dump();
  for (const LandmarkObservation& t : found.landmarks) {
    const Vec2 truth = t.truth_id == 11 ? Vec2(5.0, -1.0) : (t.truth_id == 12 ? Vec2(9.0, 2.0) : Vec2(12.0, -3.0));
    // Within 3 sigma of the reported covariance (σ_range 4-26 cm from 5 to 12 m), and 0.5 m.
    const Vec2 e = Vec2(t.x_m, t.y_m) - truth;
    const Eigen::Matrix2d C = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(t.covariance.data());
    EXPECT_LT(std::sqrt(e.dot(C.inverse() * e)), 3.0) << t.truth_id << ": error " << e.transpose();
    EXPECT_LT(e.norm(), 0.5) << t.truth_id;
  }
  auto bare = pipeline(kForestCamera, tree_scene({}));
  EXPECT_TRUE(found_by_detector(*bare).landmarks.empty()) << bare->board->get("detector").report().dump();
}

TEST(StereoTreeDetector, WithImageErrorsTheTrunkIsStillFound) {
  auto p = pipeline(kForestCamera, tree_scene({trunk(5, 7.0, 1.5, 0.2)}, true));
  const LandmarkObservations found = found_by_detector(*p);
  ASSERT_EQ(found.landmarks.size(), 1U) << p->board->get("detector").report().dump();
  EXPECT_EQ(found.landmarks[0].truth_id, 5U);
  EXPECT_NEAR(found.landmarks[0].x_m, 7.0, 0.25);
  EXPECT_NEAR(found.landmarks[0].y_m, 1.5, 0.1);
  // Measured: 0.51 m. The defocus blur (0.7 px) widens the silhouette by about a pixel.
  EXPECT_NEAR(found.landmarks[0].diameter_m, 0.4, 0.15);
}

/// A rock: a half-buried, slightly irregular ellipsoid standing `height_m` out of the flat ground.
world::BlobShape rock(double x, double y, double diameter_m, double height_m) {
  world::BlobShape b;
  b.centre = Vec3(x, y, 0.0);
  b.semi_axes = Vec3(0.5 * diameter_m, 0.5 * diameter_m, height_m);
  b.ground_z = 0.0;
  b.irregularity = 0.1;
  b.shape_seed = 7;
  return b;
}

// A mast camera as on a rover: 1.6 m up, 0.3 rad down, 45 deg field of view.
const std::string kMastCamera =
    "width_px: 640, height_px: 480, hfov_rad: 0.785, baseline_m: 0.3, z_m: 1.6, pitch_rad: 0.3, x_m: 0.5, "
    "texture_wavelength_m: 0.1";

void expect_rock_at(const LandmarkObservations& found, std::uint32_t id, const Vec2& where, double diameter_m,
                    double tolerance_m) {
  const auto it = std::find_if(found.landmarks.begin(), found.landmarks.end(),
                               [&](const LandmarkObservation& l) { return l.truth_id == id; });
  ASSERT_NE(it, found.landmarks.end()) << "rock " << id << " not found";
  EXPECT_EQ(it->landmark_class, "rock");
  EXPECT_NEAR(it->x_m, where.x(), tolerance_m) << id;
  EXPECT_NEAR(it->y_m, where.y(), tolerance_m) << id;
  EXPECT_NEAR(it->diameter_m, diameter_m, 0.25 * diameter_m) << id;
}

TEST(StereoRockDetector, FindsASingleRockWhereItLies) {
  // 0.8 m across, 0.4 m high, 6 m ahead of the base and 0.8 m to the right.
  for (const bool errors : {false, true}) {
    auto p = pipeline(kMastCamera, rock_scene({rock(6.0, -0.8, 0.8, 0.4)}, errors));
    const LandmarkObservations found = found_by_detector(*p);
    ASSERT_EQ(found.landmarks.size(), 1U) << (errors ? "with" : "without") << " error models: "
                                          << p->board->get("detector").report().dump();
    // Measured: (6.02, -0.81), 0.86 m; with the error models (5.98, -0.81), 0.85 m.
    expect_rock_at(found, 100, Vec2(6.0, -0.8), 0.8, 0.15);
  }
}

TEST(StereoRockDetector, FindsSeveralRocksAndNoneOnBareGround) {
  const std::vector<world::BlobShape> rocks{rock(4.0, 0.6, 0.6, 0.3), rock(7.0, -1.5, 1.0, 0.5), rock(9.0, 1.5, 0.7, 0.35)};
  auto p = pipeline(kMastCamera, rock_scene(rocks, true));
  const LandmarkObservations found = found_by_detector(*p);
  EXPECT_EQ(found.landmarks.size(), 3U) << p->board->get("detector").report().dump();
  // Measured: (4.03, 0.60) 0.64 m, (7.09, -1.49) 1.12 m, (8.94, 1.49) 0.69 m.
  expect_rock_at(found, 100, Vec2(4.0, 0.6), 0.6, 0.15);
  expect_rock_at(found, 101, Vec2(7.0, -1.5), 1.0, 0.2);
  expect_rock_at(found, 102, Vec2(9.0, 1.5), 0.7, 0.25);
  auto bare = pipeline(kMastCamera, rock_scene({}, true));
  EXPECT_TRUE(found_by_detector(*bare).landmarks.empty()) << bare->board->get("detector").report().dump();
}

}  // namespace
}  // namespace vtb::perception
