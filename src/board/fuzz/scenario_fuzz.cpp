// libFuzzer harness: YAML text through the scenario loader, the `--set` overrides and the checked
// board construction (components, parameters, connections, frames, order, schedule), without
// running it. Worlds and sensors are not built: the registry holds the board's util components
// and the fuzz-local types below (several port types, every parameter type, fixed and moving
// frames). The only acceptable failure is vtb::InputError; anything else (a crash, a sanitizer
// report, another exception, a hang, an allocation beyond libFuzzer's -rss_limit_mb) is a finding.
//
// Lines of the input that start with "#set " are `--set` overrides (YAML comments, so they do not
// disturb the scenario): "#set g.gain=2".
//
// Build and run (clang only): `make fuzz` runs it for FUZZ_SECONDS after the MCAP fuzzer, or
//   cmake -S . -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DVTB_BUILD_FUZZ=ON -DVTB_BUILD_TESTS=OFF \
//         -DVTB_BUILD_BENCH=OFF -DCMAKE_BUILD_TYPE=RelWithDebInfo \
//         -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
//   ninja -C build/fuzz scenario_fuzz
//   build/fuzz/src/board/scenario_fuzz -max_len=16384 -timeout=10 /tmp/scenario_corpus src/board/fuzz/corpus

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "vtb/board/board.hpp"
#include "vtb/board/graph.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/board/types.hpp"
#include "vtb/core/error.hpp"
#include "vtb/core/geometry.hpp"

namespace vtb::fuzz {
namespace {

/// Declares a fixed frame from its parameters (a sensor mount) and has ports of two types.
class Mount final : public Component {
 public:
  explicit Mount(const ComponentContext& ctx) : Component(ctx) { periodic(10.0, 1000.0); }
  void configure() override {
    Isometry3 T = Isometry3::Identity();
    const auto& xyz = xyz_.value();
    for (std::size_t i = 0; i < xyz.size() && i < 3; ++i) T.translation()[static_cast<Eigen::Index>(i)] = xyz[i];
    declare_frame(child_.value(), parent_.value(), T);
  }
  void tick(TimeNs) override {}

 private:
  Param<std::string>& parent_ = param("parent", "base_link").one_of({"map", "odom", "base_link", "camera"}).doc("parent frame");
  Param<std::string>& child_ = param("child", "sensor").doc("the frame this mount defines");
  Param<std::vector<double>>& xyz_ = param<std::vector<double>>("xyz_m", {0.0, 0.0, 0.0}).range(-100, 100).doc("offset");
  Input<Scalar>& in_ = input<Scalar>("in", InputKind::kTrigger, "scalar");
  Output<Vector3>& pos_ = output<Vector3>("pos", "a vector");
  Output<Event>& event_ = output<Event>("event", "events");
};

/// Every parameter type and four port types, trigger and passive, and a moving frame on an input.
class Multi final : public Component {
 public:
  explicit Multi(const ComponentContext& ctx) : Component(ctx) {
    declare_moving_frame("fuzz_odom", "map", pose_in_);
    bypass(a_, a_out_);
  }
  void react(TimeNs) override {}

 private:
  Param<bool>& flag_ = param<bool>("flag", false).doc("a switch").runtime();
  Param<std::int64_t>& count_ = param("count", 3).range(0, 100).doc("a count");
  Param<double>& x_ = param<double>("x").doc("a required number").runtime();
  Param<std::string>& mode_ = param("mode", "fast").one_of({"fast", "slow"}).doc("a choice").runtime();
  Param<std::vector<double>>& gains_ = param<std::vector<double>>("gains", {1.0}).at_least(0.0).doc("gains");
  Input<Scalar>& a_ = input<Scalar>("a", InputKind::kTrigger, "scalar trigger");
  Input<Vector3>& v_ = input<Vector3>("v", InputKind::kPassive, "vector, passive");
  Input<Event>& e_ = input<Event>("e", InputKind::kTrigger, "events");
  Input<Pose2DWithCovariance>& pose_in_ = input<Pose2DWithCovariance>("pose", InputKind::kPassive, "pose, passive");
  Output<Scalar>& a_out_ = output<Scalar>("out", "scalar");
  Output<Vector3>& v_out_ = output<Vector3>("vec", "vector");
  Output<Pose2DWithCovariance>& pose_out_ = output<Pose2DWithCovariance>("pose_out", "pose");
};

const Registry& registry() {
  static const Registry r = [] {
    Registry reg;
    register_board_types(reg);
    reg.add_component<Mount>("fuzz.mount", ComponentKind::kSimulatedSensor, "a fixed frame and two ports");
    reg.add_component<Multi>("fuzz.multi", ComponentKind::kPerception, "every parameter type, four port types");
    return reg;
  }();
  return r;
}

}  // namespace
}  // namespace vtb::fuzz

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    vtb::Scenario scenario = vtb::parse_scenario(text, "fuzz.yaml");
    for (std::size_t pos = 0; pos < text.size();) {
      std::size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      const std::string_view line(text.data() + pos, end - pos);
      if (line.starts_with("#set ")) vtb::add_override(scenario, std::string(line.substr(5)));
      pos = end + 1;
    }
    const vtb::Board board(scenario, vtb::fuzz::registry());
    (void)vtb::to_dot(vtb::board_graph(board, vtb::fuzz::registry()));
  } catch (const vtb::InputError&) {
    // bad input, reported as such: fine
  }
  return 0;
}
