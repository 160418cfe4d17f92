#pragma once
// Components used only by the board's tests.

#include <vector>

#include "vtb/board/board.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/board/util_components.hpp"

namespace vtb::test {

/// Keeps every sample it receives (trigger input "in").
class Sink final : public Component {
 public:
  explicit Sink(const ComponentContext& ctx) : Component(ctx) {}
  void react(TimeNs now) override {
    in.consume([&](const Sample<Scalar>& s) {
      samples.push_back(s);
      reacted_at.push_back(now);
    });
  }
  Input<Scalar>& in = input<Scalar>("in", InputKind::kTrigger, "anything", 4);
  std::vector<Sample<Scalar>> samples;
  std::vector<TimeNs> reacted_at;
};

/// Reads its passive input only when it ticks (at 1 Hz by default).
class SlowReader final : public Component {
 public:
  explicit SlowReader(const ComponentContext& ctx) : Component(ctx) { periodic(1.0); }
  void tick(TimeNs) override {
    if (auto s = in.latest()) last = s->value().value;
  }
  Input<Scalar>& in = input<Scalar>("in", InputKind::kPassive, "read at tick", 2);
  double last = 0.0;
};

/// Has a required parameter and a Vector3 input (for type-mismatch tests).
class NeedsParam final : public Component {
 public:
  explicit NeedsParam(const ComponentContext& ctx) : Component(ctx) {}
  Param<double>& size = param<double>("size_m").unit("m").at_least(0.0).doc("a required size");
  Param<std::string>& mode = param("mode", "fast").one_of({"fast", "slow"}).doc("a choice");
  Input<Vector3>& vec = input<Vector3>("vec", InputKind::kTrigger, "a vector");
};

inline Registry test_registry() {
  Registry r;
  register_board_types(r);
  r.add_component<Sink>("test.sink", ComponentKind::kUtility, "keeps samples");
  r.add_component<SlowReader>("test.slow_reader", ComponentKind::kUtility, "reads passively");
  r.add_component<NeedsParam>("test.needs_param", ComponentKind::kUtility, "has a required parameter");
  return r;
}

/// Builds a board from YAML text with the test registry.
inline std::unique_ptr<Board> board_from(const std::string& yaml, std::vector<std::string> sets = {}) {
  static const Registry registry = test_registry();
  Scenario s = parse_scenario(yaml, "test.yaml");
  for (const auto& set : sets) add_override(s, set);
  return std::make_unique<Board>(s, registry);
}

}  // namespace vtb::test
