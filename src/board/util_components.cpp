#include "vtb/board/util_components.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "vtb/board/registry.hpp"

namespace vtb {
namespace util {

Constant::Constant(const ComponentContext& ctx) : Component(ctx) { periodic(1.0); }
void Constant::tick(TimeNs now) { out_.publish(now, Scalar{value_.value()}); }

RandomWalk::RandomWalk(const ComponentContext& ctx) : Component(ctx) { periodic(10.0); }
void RandomWalk::tick(TimeNs now) {
  x_ += rng().normal(0.0, sigma_.value());
  out_.publish(now, Scalar{x_});
}

Gain::Gain(const ComponentContext& ctx) : Component(ctx) {}
void Gain::react(TimeNs) {
  in_.consume([&](const Sample<Scalar>& s) {
    out_.publish(make_sample(s.stamp, s.frame, Scalar{s->value * gain_.value()}));
  });
}

Pass::Pass(const ComponentContext& ctx) : Component(ctx) { bypass(in_, out_); }
void Pass::react(TimeNs) {
  in_.consume([&](const Sample<Scalar>& s) { out_.publish(s); });
}

Sum::Sum(const ComponentContext& ctx) : Component(ctx) {}
void Sum::react(TimeNs) {
  const auto b = b_.latest();
  const double b_value = b ? b->value().value : 0.0;
  a_.consume([&](const Sample<Scalar>& a) { out_.publish(make_sample(a.stamp, a.frame, Scalar{a->value + b_value})); });
}

Counter::Counter(const ComponentContext& ctx) : Component(ctx) {}
void Counter::react(TimeNs) {
  in_.consume([&](const Sample<Scalar>& s) {
    const double v = s->value;
    min_ = count_ == 0 ? v : std::min(min_, v);
    max_ = count_ == 0 ? v : std::max(max_, v);
    sum_ += v;
    sum_sq_ += v * v;
    ++count_;
  });
}
nlohmann::json Counter::report() const {
  const double n = static_cast<double>(count_);
  // No samples: the mean and rms are undefined (null in summary.json), not 0.
  const nlohmann::json mean = count_ ? nlohmann::json(sum_ / n) : nlohmann::json(nullptr);
  const nlohmann::json rms = count_ ? nlohmann::json(std::sqrt(sum_sq_ / n)) : nlohmann::json(nullptr);
  return {{"count", count_},
          {"mean", count_ ? sum_ / n : 0.0},
          {"min", min_},
          {"max", max_},
          {"metrics", {{name() + ".count", count_}, {name() + ".mean", mean}, {name() + ".rms", rms}}}};
}

StopWhen::StopWhen(const ComponentContext& ctx) : Component(ctx) {}
void StopWhen::react(TimeNs) {
  in_.consume([&](const Sample<Scalar>& s) {
    if (std::abs(s->value) >= threshold_.value() && !stop_requested()) {
      request_stop(fmt::format("value {} reached the threshold {}", s->value, threshold_.value()));
    }
  });
}

}  // namespace util

void register_board_types(Registry& registry) {
  registry.add_payload<Scalar>();
  registry.add_payload<Vector3>();
  registry.add_payload<Pose2DWithCovariance>();
  registry.add_payload<Pose3DWithCovariance>();
  registry.add_payload<Event>();
  registry.add_component<util::Constant>("util.constant", ComponentKind::kUtility, "Publishes a constant scalar at its rate.");
  registry.add_component<util::RandomWalk>(
      "util.random_walk", ComponentKind::kUtility, "A Gaussian random walk from the component's own random stream (a test signal).");
  registry.add_component<util::Gain>("util.gain", ComponentKind::kUtility, "Multiplies every input sample by a runtime-changeable gain.");
  registry.add_component<util::Pass>("util.pass", ComponentKind::kUtility, "Republishes every input sample unchanged (shares the payload).");
  registry.add_component<util::Sum>("util.sum", ComponentKind::kUtility, "Adds the latest passive input b to every sample of the trigger input a.");
  registry.add_component<util::Counter>("util.counter", ComponentKind::kUtility,
                                        "Counts the samples it receives and reports count, mean, min and max.");
  registry.add_component<util::StopWhen>("util.stop_when", ComponentKind::kUtility,
                                         "Ends the run when the input's magnitude reaches a threshold.");
}

}  // namespace vtb
