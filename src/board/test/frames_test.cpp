#include <gtest/gtest.h>

#include <cmath>

#include "test_components.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/core/error.hpp"

namespace vtb {
namespace {

Isometry3 pose(double x, double y, double z, double yaw, double pitch = 0.0) {
  Isometry3 T = Isometry3::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY())).toRotationMatrix();
  T.translation() = Vec3(x, y, z);
  return T;
}

FrameLink link(std::string parent, std::string child, const Isometry3& T, std::string by = "test") {
  return FrameLink{std::move(parent), std::move(child), T, std::move(by)};
}

// base_link -> laser (a mount), base_link -> camera -> camera_optical, world -> map.
FrameTree rover_tree() {
  FrameTree tree;
  tree.add(link("base_link", "laser", pose(2.4, 0.0, 1.5, 3.14159265)));
  tree.add(link("base_link", "camera", pose(0.7, 0.1, 1.2, 0.2, 0.15)));
  tree.add(link("camera", "camera_optical", pose(0.0, 0.0, 0.0, -1.5707963267948966)));
  tree.add(link("world", "map", Isometry3::Identity()));
  return tree;
}

void expect_near(const Isometry3& a, const Isometry3& b) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-12) << a.matrix() << "\nvs\n" << b.matrix();
}

TEST(FrameTree, ADeclaredLinkComesBackBitIdentically) {
  const FrameTree tree = rover_tree();
  const Isometry3 T = pose(2.4, 0.0, 1.5, 3.14159265);
  EXPECT_EQ(tree.lookup("base_link", "laser").matrix(), T.matrix());  // exact: the detectors' mounts
  EXPECT_EQ(tree.lookup("laser", "laser").matrix(), Isometry3::Identity().matrix());
}

TEST(FrameTree, LooksUpThroughChainsInversesAndSiblings) {
  const FrameTree tree = rover_tree();
  const Isometry3 T_base_laser = pose(2.4, 0.0, 1.5, 3.14159265);
  const Isometry3 T_base_camera = pose(0.7, 0.1, 1.2, 0.2, 0.15);
  const Isometry3 T_camera_optical = pose(0.0, 0.0, 0.0, -1.5707963267948966);
  expect_near(tree.lookup("base_link", "camera_optical"), T_base_camera * T_camera_optical);
  expect_near(tree.lookup("camera_optical", "base_link"), (T_base_camera * T_camera_optical).inverse());
  expect_near(tree.lookup("laser", "camera_optical"), T_base_laser.inverse() * T_base_camera * T_camera_optical);
  expect_near(tree.lookup("camera", "laser"), T_base_camera.inverse() * T_base_laser);
  // A point seen by the laser, in the optical frame and back.
  const Vec3 p_laser(3.0, -1.0, 0.2);
  const Vec3 p_optical = tree.lookup("camera_optical", "laser") * p_laser;
  EXPECT_LT((tree.lookup("laser", "camera_optical") * p_optical - p_laser).norm(), 1e-12);
}

TEST(FrameTree, AnUnknownFrameNamesTheFramesThereAre) {
  const FrameTree tree = rover_tree();
  try {
    (void)tree.lookup("base_link", "laser_front");
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'laser_front'"), std::string::npos) << m;
    EXPECT_NE(m.find("base_link, camera, camera_optical, laser, map, world"), std::string::npos) << m;
  }
  EXPECT_THROW((void)FrameTree{}.lookup("base_link", "laser"), InputError);
}

TEST(FrameTree, UnconnectedPartsHaveNoFixedTransform) {
  const FrameTree tree = rover_tree();
  try {
    (void)tree.lookup("map", "laser");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unconnected"), std::string::npos) << e.what();
  }
}

TEST(FrameTree, AFrameHasOneParentAndNoCycle) {
  FrameTree tree = rover_tree();
  // The same declaration again (playback re-declaring a recorded frame) is accepted.
  EXPECT_NO_THROW(tree.add(link("base_link", "laser", pose(2.4, 0.0, 1.5, 3.14159265), "replay")));
  EXPECT_EQ(tree.links().size(), 4u);
  try {
    tree.add(link("base_link", "laser", pose(2.5, 0.0, 1.5, 3.14159265), "other"));
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'laser' is declared twice: by test (parent 'base_link') and by other"), std::string::npos) << m;
  }
  EXPECT_THROW(tree.add(link("map", "laser", Isometry3::Identity())), InputError);
  EXPECT_THROW(tree.add(link("camera_optical", "base_link", Isometry3::Identity())), InputError);  // a cycle
  EXPECT_THROW(tree.add(link("odom", "odom", Isometry3::Identity())), InputError);
  EXPECT_THROW(tree.add(link("", "odom", Isometry3::Identity())), InputError);
}

TEST(FrameTree, JsonRoundTripIsBitIdentical) {
  const FrameTree tree = rover_tree();
  const FrameTree back = FrameTree::from_json(nlohmann::json::parse(tree.to_json().dump()), "replay");
  ASSERT_EQ(back.links().size(), tree.links().size());
  for (std::size_t i = 0; i < tree.links().size(); ++i) {
    EXPECT_EQ(back.links()[i].parent, tree.links()[i].parent);
    EXPECT_EQ(back.links()[i].child, tree.links()[i].child);
    EXPECT_EQ(back.links()[i].T_parent_child.matrix(), tree.links()[i].T_parent_child.matrix());
    EXPECT_EQ(back.links()[i].declared_by, "replay");
  }
  EXPECT_THROW((void)FrameTree::from_json(nlohmann::json::object(), "x"), InputError);
  EXPECT_THROW((void)FrameTree::from_json(nlohmann::json::parse(R"([{"parent": "a", "child": "b"}])"), "x"), InputError);
}

TEST(FrameLookup, CachesPerFrameAndFailsOnUnknownFrames) {
  const FrameTree tree = rover_tree();
  FrameLookup lookup("base_link");
  const Isometry3& a = lookup.T_target(tree, Frame("laser"));
  const Isometry3& b = lookup.T_target(tree, Frame("laser"));
  EXPECT_EQ(&a, &b);
  EXPECT_EQ(a.matrix(), tree.lookup("base_link", "laser").matrix());
  EXPECT_EQ(lookup.T_target(tree, Frame("camera")).matrix(), tree.lookup("base_link", "camera").matrix());
  EXPECT_THROW((void)lookup.T_target(tree, Frame("lidar")), InputError);
}

// ---- the board's tree ----

/// Declares a mount from its parameters and a moving frame on its output and on its input.
class Mounted final : public Component {
 public:
  explicit Mounted(const ComponentContext& ctx) : Component(ctx) {
    declare_moving_frame("odom", "map", out);
    declare_moving_frame("base_link", "odom", in);
  }
  void configure() override { declare_frame(name(), "base_link", pose(x.value(), 0.0, 1.0, 0.0)); }
  void start(TimeNs) override { T_base_self = frames().lookup("base_link", name()); }
  Param<double>& x = param<double>("x_m", 0.0).doc("mount x");
  Input<Scalar>& in = input<Scalar>("in", InputKind::kPassive, "anything");
  Output<Scalar>& out = output<Scalar>("out", "anything", "map");
  Isometry3 T_base_self = Isometry3::Identity();
};

std::unique_ptr<Board> mounted_board(const std::string& components, const std::string& connections = "") {
  static const Registry registry = [] {
    Registry r = test::test_registry();
    r.add_component<Mounted>("test.mounted", ComponentKind::kSimulatedSensor, "declares frames");
    return r;
  }();
  Scenario s = parse_scenario("seed: 1\nduration: 1\ncomponents:\n" + components + connections, "test.yaml");
  return std::make_unique<Board>(s, registry);
}

TEST(BoardFrames, CollectsEveryDeclarationAfterConfigure) {
  auto board = mounted_board(
      "  - name: a\n    type: test.mounted\n    params: {x_m: 2}\n"
      "  - name: b\n    type: test.mounted\n    params: {x_m: -1}\n"
      "  - name: c\n    type: util.constant\n",
      "connections:\n  - c.out -> a.in\n");
  EXPECT_EQ(board->frames().frames(), (std::vector<std::string>{"a", "b", "base_link"}));
  EXPECT_EQ(board->frames().lookup("base_link", "b").translation(), Vec3(-1.0, 0.0, 1.0));
  // a's input is connected (c.out carries odom -> base_link); b's is not, so b declares neither
  // of its moving frames.
  ASSERT_EQ(board->moving_frames().size(), 2u);
  EXPECT_EQ(board->moving_frames()[0].child, "odom");
  EXPECT_EQ(board->moving_frames()[0].source, board->get("a").find_output("out"));
  EXPECT_EQ(board->moving_frames()[1].child, "base_link");
  EXPECT_EQ(board->moving_frames()[1].parent, "odom");
  EXPECT_EQ(board->moving_frames()[1].source, board->get("c").find_output("out"));
  EXPECT_EQ(board->moving_frames()[1].declared_by, "a");

  board->get("a").start(0);
  EXPECT_EQ(static_cast<Mounted&>(board->get("a")).T_base_self.translation(), Vec3(2.0, 0.0, 1.0));
}

TEST(BoardFrames, AFrameBothFixedAndMovingIsAnError) {
  // A sensor named "odom" mounts the frame "odom" on base_link, and its output also declares
  // "odom" as moving in the map: one frame, two parents.
  try {
    (void)mounted_board("  - name: odom\n    type: test.mounted\n  - name: c\n    type: util.constant\n",
                        "connections:\n  - c.out -> odom.in\n");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 'odom'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vtb
