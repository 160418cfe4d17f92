#pragma once
// Small general-purpose components (util.*): signal sources, scaling, summing, counting and
// stopping. They make scenarios and tests of the board itself possible without a world.

#include "vtb/board/component.hpp"
#include "vtb/board/types.hpp"

namespace vtb::util {

/// util.constant: publishes a constant scalar at its rate (`value` is runtime-changeable).
class Constant final : public Component {
 public:
  explicit Constant(const ComponentContext& ctx);
  void tick(TimeNs now) override;

 private:
  Output<Scalar>& out_ = output<Scalar>("out", "the constant value");
  Param<double>& value_ = param<double>("value", 0.0).doc("the value to publish").runtime();
};

/// util.random_walk: a Gaussian random walk x_k = x_{k-1} + N(0, sigma²), from its own stream.
class RandomWalk final : public Component {
 public:
  explicit RandomWalk(const ComponentContext& ctx);
  void tick(TimeNs now) override;

 private:
  Output<Scalar>& out_ = output<Scalar>("out", "the walk's current value");
  Param<double>& sigma_ = param<double>("sigma", 1.0).at_least(0.0).doc("standard deviation of one step");
  Param<double>& start_ = param<double>("start", 0.0).doc("initial value");
  double x_ = 0.0;
  void start(TimeNs) override { x_ = start_.value(); }
};

/// util.gain: multiplies each input sample by `gain` (runtime-changeable).
class Gain final : public Component {
 public:
  explicit Gain(const ComponentContext& ctx);
  void react(TimeNs now) override;

 private:
  Input<Scalar>& in_ = input<Scalar>("in", InputKind::kTrigger, "value to scale");
  Output<Scalar>& out_ = output<Scalar>("out", "scaled value");
  Param<double>& gain_ = param<double>("gain", 1.0).doc("factor applied to every sample").runtime();
};

/// util.pass: republishes every input sample unchanged (same payload, no copy).
class Pass final : public Component {
 public:
  explicit Pass(const ComponentContext& ctx);
  void react(TimeNs now) override;

 private:
  Input<Scalar>& in_ = input<Scalar>("in", InputKind::kTrigger, "samples to forward");
  Output<Scalar>& out_ = output<Scalar>("out", "the same samples");
};

/// util.sum: a + latest b, run when `a` has fresh data (b is read passively).
class Sum final : public Component {
 public:
  explicit Sum(const ComponentContext& ctx);
  void react(TimeNs now) override;

 private:
  Input<Scalar>& a_ = input<Scalar>("a", InputKind::kTrigger, "first term; triggers");
  Input<Scalar>& b_ = input<Scalar>("b", InputKind::kPassive, "second term; its latest value is used (0 before any)");
  Output<Scalar>& out_ = output<Scalar>("out", "a + b");
};

/// util.counter: counts and summarizes the samples it receives (count, mean, min, max in the report;
/// count, mean and rms also as metrics `<name>.count`, `<name>.mean`, `<name>.rms` for sweeps).
class Counter final : public Component {
 public:
  explicit Counter(const ComponentContext& ctx);
  void react(TimeNs now) override;
  [[nodiscard]] nlohmann::json report() const override;
  [[nodiscard]] std::uint64_t count() const { return count_; }

 private:
  Input<Scalar>& in_ = input<Scalar>("in", InputKind::kTrigger, "samples to count");
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double sum_sq_ = 0.0;
  double min_ = 0.0;
  double max_ = 0.0;
};

/// util.stop_when: asks the run to stop when the input reaches a threshold.
class StopWhen final : public Component {
 public:
  explicit StopWhen(const ComponentContext& ctx);
  void react(TimeNs now) override;

 private:
  Input<Scalar>& in_ = input<Scalar>("in", InputKind::kTrigger, "value to watch");
  Param<double>& threshold_ = param<double>("threshold").doc("stop when |value| >= threshold");
};

}  // namespace vtb::util
