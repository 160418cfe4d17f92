// sim.stereo_camera -> perception.stereo_disparity on a board: the pair rectified from the images
// and the frame tree (distortion on), and the depth it gives against the simulated ground.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/perception/register.hpp"
#include "vtb/perception/stereo_disparity.hpp"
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

std::unique_ptr<Pipeline> pipeline(const std::string& camera_params) {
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
  p->resources.put(std::make_shared<const world::World>(std::move(content)));
  const std::string yaml =
      "seed: 3\nduration: 1\ncomponents:\n  - name: pose\n    type: test.origin_pose\n"
      "  - name: cam\n    type: sim.stereo_camera\n    params: {" + camera_params + "}\n"
      "  - name: stereo\n    type: perception.stereo_disparity\n"
      "connections:\n  - pose.truth -> cam.truth\n  - cam.left -> stereo.left\n  - cam.right -> stereo.right\n";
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

}  // namespace
}  // namespace vtb::perception
