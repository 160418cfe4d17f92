// perception.stereo_disparity on a board: pairs by stamp, the stage's result on its outputs,
// depth from the baseline, and bad input; perception.stereo_vo on the same pairs.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "vtb/board/board.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/core/error.hpp"
#include "vtb/perception/register.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/perception/stereo_disparity.hpp"

namespace vtb::perception {
namespace {

constexpr int kDisparity = 10;
constexpr double kFocalPx = 200.0;

/// A random texture and the same seen kDisparity px further left, as mono8 images.
std::pair<Image, Image> texture_pair(std::uint32_t width, std::uint32_t height) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat wide(static_cast<int>(height), static_cast<int>(width) + kDisparity, CV_8UC1);
  for (int y = 0; y < wide.rows; ++y) {
    for (int x = 0; x < wide.cols; ++x) wide.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(byte(rng));
  }
  cv::GaussianBlur(wide, wide, cv::Size(3, 3), 0.8);
  const cv::Rect left_roi(0, 0, static_cast<int>(width), static_cast<int>(height));
  const cv::Rect right_roi(kDisparity, 0, static_cast<int>(width), static_cast<int>(height));
  const double c = 0.5 * (static_cast<double>(width) - 1.0);
  return {to_image(wide(left_roi).clone(), kFocalPx, kFocalPx, c, c),
          to_image(wide(right_roi).clone(), kFocalPx, kFocalPx, c, c)};
}

/// Publishes a texture pair at 2 Hz; the right image `right_delay_ms` later than the left, and
/// `right_width` wide (to test a size mismatch).
class PairSource final : public Component {
 public:
  explicit PairSource(const ComponentContext& ctx) : Component(ctx) { periodic(2.0); }
  void configure() override {
    // A camera on base_link looking forward (its optical frame as sim.camera declares it).
    declare_frame(name(), kBaseLinkFrame, Isometry3::Identity());
    Isometry3 T = Isometry3::Identity();
    T.linear() << 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0;
    declare_frame(optical_frame(name()), name(), T);
  }
  void tick(TimeNs now) override {
    auto [l, r] = texture_pair(160, 60);
    if (right_width.value() != 160) r = texture_pair(static_cast<std::uint32_t>(right_width.value()), 60).second;
    left.publish(now, std::move(l));
    right.publish(now + right_delay_ms.value() * 1000000, std::move(r));
  }
  Output<Image>& left = output<Image>("left", "left image");
  Output<Image>& right = output<Image>("right", "right image");
  Param<std::int64_t>& right_delay_ms = param<std::int64_t>("right_delay_ms", 0).doc("right image stamp offset");
  Param<std::int64_t>& right_width = param<std::int64_t>("right_width", 160).doc("right image width");
};

struct BoardRun {
  std::unique_ptr<Board> board;
  std::vector<Sample<Image>> disparity, valid, depth;
};

BoardRun run_board(const std::string& params, const std::string& source_params = "{}") {
  static const Registry registry = [] {
    Registry r;
    register_board_types(r);
    r.add_payload<Image>();
    register_perception_types(r);
    r.add_component<PairSource>("test.pair_source", ComponentKind::kSimulatedSensor, "texture pairs");
    return r;
  }();
  const Scenario s = parse_scenario("seed: 1\nduration: 1\ncomponents:\n  - name: cam\n    type: test.pair_source\n"
                                    "    params: " + source_params + "\n"
                                    "  - name: stereo\n    type: perception.stereo_disparity\n    params: " + params + "\n"
                                    "connections:\n  - cam.left -> stereo.left\n  - cam.right -> stereo.right\n",
                                    "test.yaml");
  BoardRun run;
  run.board = std::make_unique<Board>(s, registry);
  auto tap = [&run](const char* port, std::vector<Sample<Image>>& into) {
    run.board->get("stereo").find_output(port)->add_tap([&into](const OutputBase&, const AnySample& a) {
      into.push_back(Sample<Image>{a.stamp, a.frame, std::static_pointer_cast<const Image>(a.payload)});
    });
  };
  tap("disparity", run.disparity);
  tap("valid", run.valid);
  tap("depth", run.depth);
  SchedulerOptions options;
  options.duration = seconds_to_ns(1.0);
  (void)Scheduler(*run.board, options).run();
  return run;
}

TEST(StereoDisparityComponent, PublishesTheStagesResultPerPair) {
  const BoardRun run = run_board("{baseline_m: 0.2}");
  ASSERT_EQ(run.disparity.size(), 3U);  // t = 0, 0.5, 1 s
  ASSERT_EQ(run.valid.size(), 3U);
  ASSERT_EQ(run.depth.size(), 3U);
  const Image& d = run.disparity[1].value();
  EXPECT_EQ(d.encoding, "32FC1");
  EXPECT_EQ(d.width, 160U);
  EXPECT_DOUBLE_EQ(d.fx_px, kFocalPx);
  EXPECT_EQ(run.disparity[1].stamp, seconds_to_ns(0.5));
  // Exactly the pure stage's output.
  const auto [l, r] = texture_pair(160, 60);
  const Disparity expected = StereoMatcher(StereoMatcherOptions{}).match(image_view(l), image_view(r));
  std::size_t near = 0;
  for (std::uint32_t v = 0; v < d.height; ++v) {
    for (std::uint32_t u = 0; u < d.width; ++u) {
      const float got = d.depth_at(u, v);
      const float want = expected.disparity.at<float>(static_cast<int>(v), static_cast<int>(u));
      ASSERT_TRUE(got == want || (std::isnan(got) && std::isnan(want))) << u << "," << v;
      if (std::abs(got - static_cast<float>(kDisparity)) <= 0.25F) ++near;
      // Depth z = f B / d.
      const float z = run.depth[1].value().depth_at(u, v);
      if (got > 0.0F) {
        EXPECT_NEAR(z, kFocalPx * 0.2 / got, 1e-4);
      }
    }
  }
  EXPECT_GT(static_cast<double>(near), 0.95 * 160 * 60);
  EXPECT_EQ(run.board->get("stereo").report()["pairs"], 3);
  EXPECT_EQ(run.board->get("stereo").report()["unpaired_images"], 0);
}

TEST(StereoDisparityComponent, NoDepthWithoutABaseline) {
  const BoardRun run = run_board("{}");
  EXPECT_EQ(run.disparity.size(), 3U);
  EXPECT_TRUE(run.depth.empty());
}

TEST(StereoDisparityComponent, ImagesOfDifferentInstantsAreNotPaired) {
  const BoardRun run = run_board("{}", "{right_delay_ms: 10}");
  EXPECT_TRUE(run.disparity.empty());
  EXPECT_GE(run.board->get("stereo").report()["unpaired_images"].get<int>(), 3);
}

TEST(StereoDisparityComponent, BadInputIsNamed) {
  EXPECT_THROW((void)run_board("{}", "{right_width: 150}"), InputError);
  try {
    (void)run_board("{num_disparities: 40}");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("num_disparities"), std::string::npos) << e.what();
  }
  try {
    (void)run_board("{calibration: /nonexistent/stereo.yml}");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/stereo.yml"), std::string::npos) << e.what();
  }
}

// The VO on a pair that never moves: every pair after the first tracked with no motion; without
// a baseline it cannot triangulate and says so.
TEST(StereoVoComponent, AStillPairGivesNoMotionAndAMissingBaselineIsAnError) {
  Registry registry;
  register_board_types(registry);
  registry.add_payload<Image>();
  registry.add_payload<Odometry>();
  register_perception_types(registry);
  registry.add_component<PairSource>("test.pair_source", ComponentKind::kSimulatedSensor, "texture pairs");
  auto run = [&](const std::string& params) {
    const Scenario s = parse_scenario("seed: 1\nduration: 2\ncomponents:\n  - name: cam\n    type: test.pair_source\n"
                                      "  - name: vo\n    type: perception.stereo_vo\n    params: " + params + "\n"
                                      "connections:\n  - cam.left -> vo.left\n  - cam.right -> vo.right\n",
                                      "vo.yaml");
    auto board = std::make_unique<Board>(s, registry);
    SchedulerOptions options;
    options.duration = seconds_to_ns(2.0);
    (void)Scheduler(*board, options).run();
    return board;
  };
  const auto board = run("{baseline_m: 0.2, min_inliers: 10, keyframe_min_inliers: 10}");
  const nlohmann::json r = board->get("vo").report();
  EXPECT_EQ(r["pairs"], 5);  // t = 0, 0.5, ..., 2 s
  EXPECT_EQ(r["tracked"], 4) << r.dump();
  EXPECT_EQ(r["lost"], 0);
  EXPECT_LT(r["distance_m"].get<double>(), 1e-3);
  const auto pose = board->get("vo").find_output("pose")->latest_any();
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(pose->frame.name(), "vo_odom");
  const auto& p = *std::static_pointer_cast<const Pose3DWithCovariance>(pose->payload);
  EXPECT_LT(std::hypot(p.position[0], p.position[1], p.position[2]), 1e-3);
  for (double c : p.covariance) EXPECT_TRUE(std::isfinite(c));
  EXPECT_THROW((void)run("{}"), InputError);
}

}  // namespace
}  // namespace vtb::perception
