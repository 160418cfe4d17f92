// sim.stereo_camera -> perception.stereo_disparity on a board: the pair rectified from the images
// and the frame tree (distortion on), and the depth it gives against the simulated ground.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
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

std::unique_ptr<Pipeline> pipeline(const std::string& camera_params, const std::vector<world::CylinderObject>& trees = {},
                                   const std::string& detector_params = "") {
  static const Registry registry = [] {
    Registry r;
    register_board_types(r);
    register_robot_types(r);
    register_sensor_types(r);
    register_perception_types(r);
    r.add_component<OriginPose>("test.origin_pose", ComponentKind::kUtility, "the origin");
    return r;
  }();
  auto p = std::make_unique<Pipeline>();
  world::WorldContent content;
  content.heightfield = world::Heightfield(-40.0, -40.0, 0.5, 0.5, 161, 161, 0.0F);
  content.materials.add(world::Material{"ground", 0.3, 0.3});
  const world::MaterialId bark = content.materials.add(world::Material{"bark", 0.25, 0.5});
  for (world::CylinderObject tree : trees) {
    tree.material = bark;
    content.objects.add_cylinder(tree);
    content.catalogue.add({tree.id, world::ObjectClass::tree, Vec3(tree.axis_xy.x(), tree.axis_xy.y(), 0.0),
                           2.0 * tree.radius_base, tree.z_top, 0.0});
  }
  p->resources.put(std::make_shared<const world::World>(std::move(content)));
  std::string yaml =
      "seed: 3\nduration: 1\ncomponents:\n  - name: pose\n    type: test.origin_pose\n"
      "  - name: cam\n    type: sim.stereo_camera\n    params: {" + camera_params + "}\n"
      "  - name: stereo\n    type: perception.stereo_disparity\n";
  std::string connections =
      "connections:\n  - pose.truth -> cam.truth\n  - cam.left -> stereo.left\n  - cam.right -> stereo.right\n";
  if (!detector_params.empty()) {
    yaml += "  - name: trees\n    type: perception.stereo_tree_detector\n    params: " + detector_params + "\n";
    connections += "  - stereo.disparity -> trees.disparity\n  - stereo.depth -> trees.depth\n"
                   "  - stereo.valid -> trees.valid\n"
                   "  - cam.object_id -> trees.object_id\n";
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

LandmarkObservations trees_found(const Pipeline& p) {
  const auto any = p.board->get("trees").find_output("landmarks")->latest_any();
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
  auto p = pipeline(kForestCamera, {trunk(5, 7.0, 1.5, 0.2)}, "{}");
  const LandmarkObservations found = trees_found(*p);
  ASSERT_EQ(found.landmarks.size(), 1U) << p->board->get("trees").report().dump();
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
  auto p = pipeline(kForestCamera, {trunk(11, 5.0, -1.0, 0.15), trunk(12, 9.0, 2.0, 0.25), trunk(13, 12.0, -3.0, 0.3)},
                    "{}");
  const LandmarkObservations found = trees_found(*p);
  ASSERT_EQ(found.landmarks.size(), 3U) << p->board->get("trees").report().dump();
  for (const LandmarkObservation& t : found.landmarks) {
    const Vec2 truth = t.truth_id == 11 ? Vec2(5.0, -1.0) : (t.truth_id == 12 ? Vec2(9.0, 2.0) : Vec2(12.0, -3.0));
    // Within 3 sigma of the reported covariance (σ_range 4-26 cm from 5 to 12 m), and 0.5 m.
    const Vec2 e = Vec2(t.x_m, t.y_m) - truth;
    const Eigen::Matrix2d C = Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(t.covariance.data());
    EXPECT_LT(std::sqrt(e.dot(C.inverse() * e)), 3.0) << t.truth_id << ": error " << e.transpose();
    EXPECT_LT(e.norm(), 0.5) << t.truth_id;
  }
  auto bare = pipeline(kForestCamera, {}, "{}");
  EXPECT_TRUE(trees_found(*bare).landmarks.empty()) << bare->board->get("trees").report().dump();
}

}  // namespace
}  // namespace vtb::perception
