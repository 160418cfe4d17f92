// sim.camera: the shading formula on a flat plane, the sky, analytic depth, shadows, determinism.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <cstring>
#include <numbers>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/robot/register.hpp"
#include "vtb/robot/rover_component.hpp"
#include "vtb/sensors/sim/camera.hpp"
#include "vtb/sensors/sim/tof_camera.hpp"
#include "vtb/sensors/types.hpp"
#include "vtb/world/world.hpp"

namespace vtb::sim {
namespace {

/// Publishes a fixed base pose at the origin.
class FixedPose final : public Component {
 public:
  explicit FixedPose(const ComponentContext& ctx) : Component(ctx) { periodic(10.0); }
  void tick(TimeNs now) override { out_.publish(now, robot::to_pose3d(Isometry3::Identity())); }

 private:
  Output<Pose3DWithCovariance>& out_ = output<Pose3DWithCovariance>("truth", "pose", "world");
};

const Registry& registry() {
  static const Registry r = [] {
    Registry reg;
    register_board_types(reg);
    register_robot_types(reg);
    register_sensor_types(reg);
    reg.add_component<FixedPose>("test.fixed_pose", ComponentKind::kUtility, "the origin");
    return reg;
  }();
  return r;
}

constexpr double kAlbedo = 0.3;

// Flat ground at z = 0 (albedo 0.3), 60 m x 60 m; with_wall: a rock wall in the plane y = -3,
// x in [-5, 5], z in [0, 3] (between the ground under the camera and a sun in the south).
std::shared_ptr<const world::World> flat_world(bool with_wall, std::optional<world::Sun> sun = std::nullopt) {
  world::WorldContent content;
  content.sun = sun;
  content.heightfield = world::Heightfield(-30.0, -30.0, 0.5, 0.5, 121, 121, 0.0F);
  content.materials.add(world::Material{"ground", kAlbedo, 0.3});
  if (with_wall) {
    const world::MaterialId stone = content.materials.add(world::Material{"stone", 0.2, 0.6});
    world::MeshObject wall;
    wall.id = 7;
    wall.cls = world::ObjectClass::rock;
    wall.material = stone;
    wall.first_triangle = 0;
    wall.triangle_count = 2;
    content.objects.meshes.push_back(wall);
    content.objects.mesh.vertices = {{-5.0F, -3.0F, 0.0F}, {5.0F, -3.0F, 0.0F}, {5.0F, -3.0F, 3.0F}, {-5.0F, -3.0F, 3.0F}};
    content.objects.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
    content.catalogue.add({7, world::ObjectClass::rock, Vec3(0, -3, 0), 10.0, 3.0, 0.0});
  }
  return std::make_shared<const world::World>(std::move(content));
}

struct Rig {
  Resources resources;
  std::unique_ptr<Board> board;
};

std::unique_ptr<Rig> rig(const std::string& camera_params, bool with_wall = false,
                         const std::string& type = "sim.camera", std::optional<world::Sun> sun = std::nullopt) {
  auto r = std::make_unique<Rig>();
  r->resources.put(flat_world(with_wall, sun));
  const std::string yaml = "seed: 1\nduration: 1\ncomponents:\n  - name: pose\n    type: test.fixed_pose\n"
                           "  - name: cam\n    type: " + type + "\n    params: {" +
                           camera_params + "}\nconnections:\n  - pose.truth -> cam.truth\n";
  r->board = std::make_unique<Board>(parse_scenario(yaml, "camera.yaml"), registry(), &r->resources);
  SchedulerOptions options;
  options.duration = 0;
  Scheduler(*r->board, options).run();
  return r;
}

Image latest_image(const Board& board, const std::string& port) {
  const auto any = board.get("cam").find_output(port)->latest_any();
  EXPECT_TRUE(any.has_value()) << port;
  if (!any) return {};
  return *std::static_pointer_cast<const Image>(any->payload);
}

int expected_byte(double linear, double gamma) {
  return static_cast<int>(std::lround(255.0 * std::pow(std::clamp(linear, 0.0, 1.0), 1.0 / gamma)));
}

const std::string kDown = "width_px: 32, height_px: 24, hfov_rad: 1.0, z_m: 2.0, pitch_rad: 1.5707963267948966";

TEST(Camera, TheWorldsSunLightsACameraWithoutItsOwn) {
  // A world sun 0.7 rad high: the same bytes as the camera's own sun_elevation_rad 0.7 (and the
  // default azimuth); the camera's own parameters win over the world's.
  const std::string look = kDown + ", ambient: 0.1, exposure: 1.5";
  const world::Sun low{2.356194490192345, 0.7};
  const Image own = latest_image(*rig(look + ", sun_elevation_rad: 0.7")->board, "image");
  const Image from_world = latest_image(*rig(look, false, "sim.camera", low)->board, "image");
  EXPECT_EQ(own.data, from_world.data);
  const Image default_sun = latest_image(*rig(look)->board, "image");
  EXPECT_NE(default_sun.data, from_world.data) << "the default sun is 0.698 rad high";
  const Image overridden = latest_image(*rig(look + ", sun_elevation_rad: 0.6981317007977318", false, "sim.camera",
                                             low)->board, "image");
  EXPECT_EQ(overridden.data, default_sun.data);
}

TEST(Camera, FlatGroundFollowsLambert) {
  // Sun 0.7 rad above the horizon: cos(incidence) on flat ground = sin(0.7).
  auto r = rig(kDown + ", sun_elevation_rad: 0.7, ambient: 0.1, exposure: 1.5, gamma: 2.2, "
                       "tint_ground_rgb: [1.2, 1.0, 0.6]");
  const Image image = latest_image(*r->board, "image");
  ASSERT_NO_THROW(image.validate());
  ASSERT_EQ(image.encoding, "rgb8");
  ASSERT_EQ(image.width, 32u);
  ASSERT_EQ(image.height, 24u);
  EXPECT_EQ(image.step, 96u);
  EXPECT_NEAR(image.fx_px, 16.0 / std::tan(0.5), 1e-9);
  EXPECT_DOUBLE_EQ(image.cx_px, 15.5);
  EXPECT_DOUBLE_EQ(image.cy_px, 11.5);
  const double tint[3] = {1.2, 1.0, 0.6};
  const double E = std::sin(0.7) + 0.1;
  for (std::uint32_t v = 0; v < image.height; ++v) {
    for (std::uint32_t u = 0; u < image.width; ++u) {
      for (int c = 0; c < 3; ++c) {
        const int got = image.data[v * image.step + u * 3 + static_cast<std::uint32_t>(c)];
        EXPECT_NEAR(got, expected_byte(1.5 * kAlbedo * tint[c] * E, 2.2), 1) << u << "," << v << " channel " << c;
      }
    }
  }
  EXPECT_GT(image.data[0], image.data[2]);  // reddish: the tint shows
}

TEST(Camera, Mono8IsTheLuminance) {
  auto r = rig(kDown + ", encoding: mono8, sun_elevation_rad: 1.2, ambient: 0.0, exposure: 2.0, gamma: 1.0, "
                       "tint_ground_rgb: [1.0, 1.0, 1.0]");
  const Image image = latest_image(*r->board, "image");
  ASSERT_EQ(image.encoding, "mono8");
  ASSERT_EQ(image.data.size(), 32u * 24u);
  const int expected = expected_byte(2.0 * kAlbedo * std::sin(1.2), 1.0);  // 255 * 0.559 = 143
  for (std::uint8_t px : image.data) EXPECT_NEAR(px, expected, 1);
}

TEST(Camera, SkyAboveTheHorizonAndGroundBelow) {
  // Level camera 2 m up: the upper rows see the sky colour, the bottom row the ground.
  auto r = rig("width_px: 16, height_px: 12, hfov_rad: 1.2, z_m: 2.0, far_m: 1000, sky_rgb: [0.8, 0.4, 0.2]");
  const Image image = latest_image(*r->board, "image");
  for (std::uint32_t u = 0; u < image.width; ++u) {
    EXPECT_EQ(image.data[u * 3 + 0], 204) << u;  // round(255 * 0.8)
    EXPECT_EQ(image.data[u * 3 + 1], 102) << u;
    EXPECT_EQ(image.data[u * 3 + 2], 51) << u;
    const std::uint8_t* bottom = image.data.data() + 11 * image.step + u * 3;
    EXPECT_FALSE(bottom[0] == 204 && bottom[1] == 102 && bottom[2] == 51) << u;
  }
}

TEST(Camera, DepthMatchesTheAnalyticPlane) {
  // Pitched 0.4 rad down, 1.7 m up: a pixel's optical ray (xo, yo, 1) in the sensor frame is
  // (1, -xo, -yo); the plane z = 0 lies at depth h / -dz_world along the optical axis.
  const double pitch = 0.4;
  const double h = 1.7;
  auto r = rig("width_px: 40, height_px: 30, hfov_rad: 1.3, z_m: 1.7, pitch_rad: 0.4, far_m: 200, depth: true");
  const Image depth = latest_image(*r->board, "depth");
  ASSERT_EQ(depth.encoding, "32FC1");
  ASSERT_NO_THROW(depth.validate());
  const Mat3 R = Eigen::AngleAxisd(pitch, Vec3::UnitY()).toRotationMatrix();
  int ground = 0;
  int sky = 0;
  for (std::uint32_t v = 0; v < depth.height; ++v) {
    for (std::uint32_t u = 0; u < depth.width; ++u) {
      const double xo = (u - depth.cx_px) / depth.fx_px;
      const double yo = (v - depth.cy_px) / depth.fy_px;
      const Vec3 d = R * Vec3(1.0, -xo, -yo);
      const double z = h / -d.z();
      const float got = depth.depth_at(u, v);
      const Vec3 p = Vec3(0.0, 0.0, h) + z * d;  // the ground point (the plane ends at +-30 m)
      if (d.z() < 0.0 && std::abs(p.x()) < 29.0 && std::abs(p.y()) < 29.0) {
        ++ground;
        EXPECT_NEAR(got, z, 1e-3) << u << "," << v;
      } else if (d.z() >= 0.0) {
        ++sky;
        EXPECT_TRUE(std::isnan(got)) << u << "," << v;
      }
    }
  }
  EXPECT_GT(ground, 600);
  EXPECT_GT(sky, 100);
}

TEST(Camera, WallCastsAShadowOfAmbientLightOnly) {
  // Sun due south (azimuth pi), 0.5 rad high; the 3 m wall at y = -3 shades the ground north of it
  // to y = -3 + 3 / tan(0.5) = 2.49 m, so the ground under the camera (|y| < 1.5 m) is in shadow.
  const std::string params = kDown + ", sun_azimuth_rad: 3.141592653589793, sun_elevation_rad: 0.5, ambient: 0.2, "
                                     "exposure: 1.0, gamma: 1.0, tint_ground_rgb: [1, 1, 1], encoding: mono8";
  auto shadowed = rig(params, true);
  auto unshadowed = rig(params + ", shadows: false", true);
  const Image a = latest_image(*shadowed->board, "image");
  const Image b = latest_image(*unshadowed->board, "image");
  const int in_shadow = expected_byte(kAlbedo * 0.2, 1.0);
  const int lit = expected_byte(kAlbedo * (std::sin(0.5) + 0.2), 1.0);
  const std::size_t centre = 12 * a.step + 16;
  EXPECT_NEAR(a.data[centre], in_shadow, 1);
  EXPECT_NEAR(b.data[centre], lit, 1);
}

TEST(Camera, SameInputsGiveTheSameBytesWhateverTheThreadCount) {
  const std::string params = "width_px: 64, height_px: 48, z_m: 1.5, pitch_rad: 0.3, depth: true, haze_per_m: 0.02";
  auto a = rig(params, true);
  Image one_thread;
  {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one_thread = latest_image(*rig(params, true)->board, "image");
  }
  auto b = rig(params, true);
  EXPECT_EQ(latest_image(*a->board, "image"), latest_image(*b->board, "image"));
  EXPECT_EQ(latest_image(*a->board, "depth"), latest_image(*b->board, "depth"));
  EXPECT_EQ(latest_image(*a->board, "image"), one_thread);
}

TEST(Camera, BadParametersAreInputErrors) {
  EXPECT_THROW(rig("near_m: 5, far_m: 1"), InputError);
  EXPECT_THROW(rig("sky_rgb: [0.5, 0.5]"), InputError);
  EXPECT_THROW(rig("encoding: bgr8"), InputError);
}

// ---- sim.stereo_camera ----

// Looking straight down from 2 m with f = 100 px and a 0.2 m baseline: the ground is at
// disparity f B / z = 10 px exactly.
const std::string kDownView = "width_px: 96, height_px: 64, fx_px: 100, z_m: 2.0, pitch_rad: 1.5707963267948966";
const std::string kStereoDown = kDownView + ", baseline_m: 0.2, shadows: false";

TEST(StereoCamera, TheRightImageIsTheLeftShiftedByTheDisparity) {
  auto r = rig(kStereoDown, false, "sim.stereo_camera");
  const Image left = latest_image(*r->board, "left");
  const Image right = latest_image(*r->board, "right");
  ASSERT_EQ(left.encoding, "mono8");
  ASSERT_EQ(right.width, 96U);
  EXPECT_TRUE(left.distortion.empty());
  // The textured ground: neighbouring pixels differ (stereo can match) ...
  int differ = 0;
  for (std::uint32_t u = 1; u < left.width; ++u) differ += left.data[30 * left.step + u] != left.data[30 * left.step + u - 1];
  EXPECT_GT(differ, 40);
  // ... and the right image shows the left one's ground point 10 px further left.
  int same = 0;
  int all = 0;
  for (std::uint32_t v = 0; v < left.height; ++v) {
    for (std::uint32_t u = 10; u < left.width; ++u) {
      ++all;
      same += std::abs(int{left.data[v * left.step + u]} - int{right.data[v * right.step + u - 10]}) <= 1;
    }
  }
  EXPECT_GT(same, 0.98 * all) << same << " of " << all;
  // The right camera's frames: 0.2 m along the left optical x axis.
  const FrameTree& frames = r->board->frames();
  const Isometry3 T = frames.lookup("cam_optical", "cam_right_optical");
  EXPECT_NEAR((T.translation() - Vec3(0.2, 0.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_TRUE(T.linear().isIdentity(1e-12));
  const auto right_sample = r->board->get("cam").find_output("right")->latest_any();
  ASSERT_TRUE(right_sample.has_value());
  EXPECT_EQ(right_sample->frame.name(), "cam_right");
}

TEST(StereoCamera, TruthImagesGiveDepthAndObjectIds) {
  // Level, looking at the wall 3 m to the right (yaw -90 degrees): wall pixels hold id 7, the
  // ground below 0 (kTerrainId), the sky above kNoObjectId; depth on the wall's axis is 3 m.
  auto r = rig("width_px: 64, height_px: 48, fx_px: 50, z_m: 1.0, yaw_rad: -1.5707963267948966", true,
               "sim.stereo_camera");
  const Image ids = latest_image(*r->board, "object_id");
  const Image depth = latest_image(*r->board, "depth");
  ASSERT_EQ(ids.encoding, "32SC1");
  auto id_at = [&](std::uint32_t u, std::uint32_t v) {
    std::uint32_t id = 0;
    std::memcpy(&id, ids.data.data() + v * ids.step + 4 * u, 4);
    return id;
  };
  EXPECT_EQ(id_at(32, 24), 7U);
  EXPECT_NEAR(depth.depth_at(32, 24), 3.0, 1e-4);
  EXPECT_EQ(id_at(32, 47), world::kTerrainId);  // bottom row: the ground 1 m below, in front of the wall
  EXPECT_EQ(id_at(32, 0), 7U);                 // the wall is 3 m high: 2 m above the camera at 3 m
}

TEST(StereoCamera, DistortionIsRenderedAndCarriedByTheImages) {
  CameraIntrinsics c = CameraIntrinsics::centred(96, 64, 100.0);
  c.distortion = {-0.25, 0.08, 0.001, -0.002, 0.0};
  // undistort inverts distort.
  for (const auto& [x, y] : {std::pair{0.4, -0.3}, std::pair{-0.47, 0.31}, std::pair{0.0, 0.0}}) {
    const auto ideal = c.undistort(x, y);
    const auto back = c.distort(ideal[0], ideal[1]);
    EXPECT_NEAR(back[0], x, 1e-12);
    EXPECT_NEAR(back[1], y, 1e-12);
  }
  auto r = rig(kStereoDown + ", k1: -0.25, k2: 0.08, p1: 0.001, p2: -0.002", false, "sim.stereo_camera");
  const Image left = latest_image(*r->board, "left");
  ASSERT_EQ(left.distortion.size(), 5U);
  EXPECT_DOUBLE_EQ(left.distortion[0], -0.25);
  // Barrel distortion: the straight-down view's corner pixel sees farther out than a pinhole's.
  const CameraRenderer ideal(CameraIntrinsics::centred(96, 64, 100.0), "mono8", 0.05, 500.0);
  const CameraRenderer barrel(c, "mono8", 0.05, 500.0);
  const Vec3 a = ideal.direction_sensor(0, 0);
  const Vec3 b = barrel.direction_sensor(0, 0);
  EXPECT_GT(std::hypot(b.y(), b.z()) / b.x(), std::hypot(a.y(), a.z()) / a.x());
  EXPECT_THROW(rig(kStereoDown + ", k1: -10", false, "sim.stereo_camera"), InputError);
}

TEST(StereoCamera, SameBytesWhateverTheThreadCount) {
  const std::string params = kDownView + ", baseline_m: 0.2, k1: -0.1";
  auto a = rig(params, true, "sim.stereo_camera");
  Image one_left, one_right;
  {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    auto one = rig(params, true, "sim.stereo_camera");
    one_left = latest_image(*one->board, "left");
    one_right = latest_image(*one->board, "right");
  }
  EXPECT_EQ(latest_image(*a->board, "left"), one_left);
  EXPECT_EQ(latest_image(*a->board, "right"), one_right);
}

TEST(Camera, TextureIsOffByDefaultAndTheSameForEveryCamera) {
  // sim.camera keeps plain materials unless asked (its images are those of before the texture);
  // with the same contrast it renders the very texture the stereo camera does.
  auto plain = rig(kDown + ", encoding: mono8");
  const Image p = latest_image(*plain->board, "image");
  EXPECT_TRUE(std::all_of(p.data.begin(), p.data.end(), [&](std::uint8_t b) { return b == p.data[0]; }));
  auto textured = rig(kDownView + ", shadows: false, encoding: mono8, texture_contrast: 0.5", false, "sim.camera");
  auto stereo = rig(kStereoDown, false, "sim.stereo_camera");
  EXPECT_EQ(latest_image(*textured->board, "image").data, latest_image(*stereo->board, "left").data);
}

// ---- sim.tof_camera ----

TofFrame latest_tof(const Board& board) {
  const auto any = board.get("cam").find_output("frame")->latest_any();
  EXPECT_TRUE(any.has_value());
  if (!any) return {};
  return *std::static_pointer_cast<const TofFrame>(any->payload);
}

TEST(TofCamera, DistanceAmplitudeAndIntensityFollowTheRadiometry) {
  // Looking straight down from 2 m at flat ground (albedo 0.3), sun 0.7 rad high: a pixel whose
  // ray is alpha off the axis sees the ground at r = 2 / cos(alpha), lit by the emitter at
  // incidence alpha: amplitude E 0.3 cos(alpha) / r^2, intensity that + S 0.3 (sin 0.7 + ambient).
  auto r = rig("width_px: 32, height_px: 24, hfov_rad: 1.0, z_m: 2.0, pitch_rad: 1.5707963267948966, "
               "sun_elevation_rad: 0.7, ambient: 0.1, emitter_electrons: 20000, sun_electrons: 8000, "
               "modulation_hz: 30e6",
               false, "sim.tof_camera");
  const TofFrame f = latest_tof(*r->board);
  ASSERT_NO_THROW(f.validate());
  EXPECT_EQ(f.distance.width, 32u);
  EXPECT_NEAR(f.distance.fx_px, 16.0 / std::tan(0.5), 1e-9);
  EXPECT_DOUBLE_EQ(f.modulation_hz, 30e6);
  EXPECT_DOUBLE_EQ(f.emitter_electrons, 20000.0);
  for (std::uint32_t v = 0; v < 24; ++v) {
    for (std::uint32_t u = 0; u < 32; ++u) {
      const double x = (u - f.distance.cx_px) / f.distance.fx_px, y = (v - f.distance.cy_px) / f.distance.fy_px;
      const double cos_alpha = 1.0 / std::sqrt(1.0 + x * x + y * y);
      const double range = 2.0 / cos_alpha;
      const double a = 20000.0 * kAlbedo * cos_alpha / (range * range);
      EXPECT_NEAR(f.distance.depth_at(u, v), range, 1e-4 * range) << u << "," << v;
      EXPECT_NEAR(f.amplitude.depth_at(u, v), a, 1e-3 * a) << u << "," << v;
      EXPECT_NEAR(f.intensity.depth_at(u, v), a + 8000.0 * kAlbedo * (std::sin(0.7) + 0.1), 1e-3 * a) << u << "," << v;
    }
  }
  EXPECT_DOUBLE_EQ(r->board->get("cam").report()["return_fraction"].get<double>(), 1.0);
}

TEST(TofCamera, NothingInRangeReturnsNothingAndShadowsDarkenOnlyTheBackground) {
  // Level, 2 m up: the upper half sees the sky.
  auto level = rig("width_px: 16, height_px: 12, z_m: 2.0, far_m: 40", false, "sim.tof_camera");
  const TofFrame f = latest_tof(*level->board);
  for (std::uint32_t u = 0; u < 16; ++u) {
    EXPECT_TRUE(std::isnan(f.distance.depth_at(u, 0))) << u;
    EXPECT_EQ(f.amplitude.depth_at(u, 0), 0.0F);
    EXPECT_TRUE(std::isfinite(f.distance.depth_at(u, 11))) << u;
  }
  // The wall's shadow (sun due south, 0.5 rad): the background falls to the sky light, the
  // emitter's signal stays.
  const std::string down = kDown + ", sun_azimuth_rad: 3.141592653589793, sun_elevation_rad: 0.5, ambient: 0.2";
  const TofFrame shadowed = latest_tof(*rig(down, true, "sim.tof_camera")->board);
  const TofFrame lit = latest_tof(*rig(down + ", shadows: false", true, "sim.tof_camera")->board);
  EXPECT_EQ(shadowed.amplitude, lit.amplitude);
  const float a = shadowed.amplitude.depth_at(16, 12);
  EXPECT_NEAR(shadowed.intensity.depth_at(16, 12) - a, 1e4 * kAlbedo * 0.2, 1.0);
  EXPECT_NEAR(lit.intensity.depth_at(16, 12) - a, 1e4 * kAlbedo * (std::sin(0.5) + 0.2), 1.0);
}

TEST(TofCamera, SameBytesWhateverTheThreadCount) {
  const std::string params = "width_px: 64, height_px: 48, z_m: 1.5, pitch_rad: 0.3";
  const TofFrame two = latest_tof(*rig(params, true, "sim.tof_camera")->board);
  TofFrame one;
  {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = latest_tof(*rig(params, true, "sim.tof_camera")->board);
  }
  EXPECT_EQ(two, one);
  EXPECT_THROW(rig("near_m: 5, far_m: 1", false, "sim.tof_camera"), InputError);
}

}  // namespace
}  // namespace vtb::sim
