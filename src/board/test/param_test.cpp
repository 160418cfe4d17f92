#include <gtest/gtest.h>

#include "vtb/board/component.hpp"
#include "vtb/board/param.hpp"
#include "vtb/core/error.hpp"

namespace vtb {
namespace {

TEST(Params, RangesAndTypesAreChecked) {
  Param<double> range("max_range_m", 30.0);
  range.range(0.1, 100.0).unit("m");
  range.set_json(50);
  EXPECT_EQ(range.value(), 50.0);
  EXPECT_THROW(range.set_json(200.0), InputError);
  EXPECT_THROW(range.set_json("far"), InputError);
  EXPECT_EQ(range.value(), 50.0) << "a rejected value must not change the parameter";
  EXPECT_EQ(range.range_text(), "[0.1, 100]");

  Param<std::int64_t> beams("beams", std::int64_t{180});
  beams.at_least(1);
  beams.set_json(361);
  EXPECT_EQ(beams.value(), 361);
  EXPECT_THROW(beams.set_json(2.5), InputError);
  EXPECT_THROW(beams.set_json(0), InputError);

  Param<bool> flag("flag", true);
  EXPECT_THROW(flag.set_json(1), InputError);

  Param<std::string> mode("mode", std::string("a"));
  mode.one_of({"a", "b"});
  EXPECT_THROW(mode.set_json("c"), InputError);
  mode.set_json("b");
  EXPECT_EQ(mode.value(), "b");

  Param<std::vector<double>> list("weights", std::vector<double>{1.0});
  list.range(0.0, 1.0);
  list.set_json(nlohmann::json::array({0.1, 0.2}));
  EXPECT_EQ(list.value().size(), 2u);
  EXPECT_THROW(list.set_json(nlohmann::json::array({0.1, 2.0})), InputError);
}

TEST(Params, RequiredWithoutDefault) {
  Param<double> size("size_m");
  EXPECT_TRUE(size.required());
  EXPECT_FALSE(size.has_value());
  size.set_json(1.0);
  EXPECT_TRUE(size.has_value());
}

TEST(Params, NonFiniteNumbersAreRejected) {
  Param<double> x("x", 0.0);
  EXPECT_THROW(x.set(std::numeric_limits<double>::quiet_NaN()), InputError);
  EXPECT_THROW(x.set(std::numeric_limits<double>::infinity()), InputError);
}

// Parameters bound to option fields (Component::bind): the Options struct holds the defaults,
// the parameters write through to it.
enum class Scheme { kFast, kExact };
struct FilterOptions {
  double gate_sigma = 3.0;          // default of the parameter
  std::size_t particles = 2000;
  bool adaptive = true;
  std::string label = "main";
  std::vector<double> weights{0.5, 0.5};
  Scheme scheme = Scheme::kExact;
};

class BoundComponent final : public Component {
 public:
  explicit BoundComponent(const ComponentContext& ctx) : Component(ctx) {}
  FilterOptions options;  // declared before the parameters that bind to it
  Param<double>& gate = bind("gate_sigma", options.gate_sigma).range(0.1, 10.0).doc("gate");
  Param<std::int64_t>& particles = bind("particles", options.particles).range(1, 1e6);
  Param<bool>& adaptive = bind("adaptive", options.adaptive);
  Param<std::string>& label = bind("label", options.label);
  Param<std::vector<double>>& weights = bind("weights", options.weights).range(0.0, 1.0);
  Param<std::string>& scheme = bind("scheme", options.scheme, {{"fast", Scheme::kFast}, {"exact", Scheme::kExact}});
};

TEST(Params, BoundParametersTakeTheirDefaultsFromTheOptionsAndWriteThrough) {
  BoundComponent c(ComponentContext{"c", "test.bound", 1, nullptr});
  EXPECT_EQ(c.gate.default_json(), 3.0);
  EXPECT_EQ(c.particles.default_json(), 2000);
  EXPECT_EQ(c.scheme.default_json(), "exact");
  EXPECT_EQ(c.scheme.range_text(), "one of: fast, exact");

  c.gate.set_json(5.5);
  c.particles.set_json(300);
  c.adaptive.set_json(false);
  c.label.set_json("second");
  c.weights.set_json(nlohmann::json::array({0.2, 0.3, 0.5}));
  c.scheme.set_json("fast");
  EXPECT_EQ(c.options.gate_sigma, 5.5);
  EXPECT_EQ(c.options.particles, 300u);
  EXPECT_FALSE(c.options.adaptive);
  EXPECT_EQ(c.options.label, "second");
  EXPECT_EQ(c.options.weights, (std::vector<double>{0.2, 0.3, 0.5}));
  EXPECT_EQ(c.options.scheme, Scheme::kFast);

  // A rejected value changes neither the parameter nor the field.
  EXPECT_THROW(c.gate.set_json(50.0), InputError);
  EXPECT_THROW(c.scheme.set_json("slow"), InputError);
  EXPECT_EQ(c.options.gate_sigma, 5.5);
  EXPECT_EQ(c.options.scheme, Scheme::kFast);
}

}  // namespace
}  // namespace vtb
