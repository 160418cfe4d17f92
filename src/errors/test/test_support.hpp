#pragma once
// Helpers for the error model tests: components driven without a board, hand-made scans,
// sample statistics, and a board registry with sources and sinks of sensor payloads.

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vtb/board/board.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/board/scheduler.hpp"
#include "vtb/board/util_components.hpp"
#include "vtb/errors/register.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::errors::test {

/// Creates a component outside a board, sets parameters, configures and starts it.
template <class C>
std::unique_ptr<C> make(const nlohmann::json& params = nlohmann::json::object(), std::uint64_t seed = 42,
                        const std::string& name = "model") {
  auto c = std::make_unique<C>(ComponentContext{name, "error.test", seed, nullptr});
  for (const auto& [key, value] : params.items()) {
    ParamBase* p = c->find_param(key);
    if (p == nullptr) throw std::logic_error("no parameter " + key);
    p->set_json(value);
  }
  c->configure();
  c->start(0);
  return c;
}

template <Payload T>
Sample<T> sample(TimeNs stamp, T value) {
  return make_sample(stamp, Frame("sensor"), std::move(value));
}

/// A 2D scan of n beams over [az0, az0 + n·step), all hitting `cls` at `range_m`.
inline LaserScan flat_scan(std::size_t n, float range_m, HitClass cls = HitClass::kGround, float reflectivity = 0.5F,
                           float az0 = -3.14159265F, float step = 0.0F) {
  LaserScan s;
  s.range_min_m = 0.0F;
  s.range_max_m = 100.0F;
  s.resize(n);
  const float d = step > 0.0F ? step : 6.2831853F / static_cast<float>(std::max<std::size_t>(n, 1));
  for (std::size_t i = 0; i < n; ++i) {
    s.azimuth_rad[i] = az0 + d * static_cast<float>(i);
    s.range_m[i] = range_m;
    s.reflectivity[i] = reflectivity;
    s.hit_class[i] = cls;
    s.object_id[i] = cls == HitClass::kGround ? 0U : 7U;
  }
  return s;
}

/// A scan with the given ranges (2D, 0.01 rad apart).
inline LaserScan scan_of(const std::vector<float>& ranges) {
  LaserScan s = flat_scan(ranges.size(), 1.0F, HitClass::kRock, 0.5F, 0.0F, 0.01F);
  s.range_m = ranges;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (!std::isfinite(ranges[i])) {
      s.hit_class[i] = HitClass::kNone;
      s.reflectivity[i] = 0.0F;
      s.object_id[i] = 0;
    }
  }
  return s;
}

struct Stats {
  double mean = 0.0;
  double variance = 0.0;  ///< unbiased
  std::size_t n = 0;
};
inline Stats stats_of(const std::vector<double>& x) {
  Stats s;
  s.n = x.size();
  for (double v : x) s.mean += v;
  s.mean /= static_cast<double>(s.n);
  for (double v : x) s.variance += (v - s.mean) * (v - s.mean);
  s.variance /= static_cast<double>(s.n - 1);
  return s;
}
/// Standard error of a sample variance of n normal values with variance var: var·sqrt(2/(n−1)).
inline double variance_se(double var, std::size_t n) { return var * std::sqrt(2.0 / static_cast<double>(n - 1)); }

/// Publishes `value` (set by the test) every period, stamped with the run's clock.
template <Payload T>
class Source final : public Component {
 public:
  explicit Source(const ComponentContext& ctx) : Component(ctx) { periodic(10.0); }
  void tick(TimeNs now) override {
    Sample<T> s = make_sample(now, Frame("sensor"), value);
    published.push_back(s);
    out.publish(s);
  }
  Output<T>& out = output<T>("out", "the test value");
  T value{};
  std::vector<Sample<T>> published;
};

/// Keeps every sample it receives and the instant it received it.
template <Payload T>
class Sink final : public Component {
 public:
  explicit Sink(const ComponentContext& ctx) : Component(ctx) {}
  void react(TimeNs now) override {
    in.consume([&](const Sample<T>& s) {
      samples.push_back(s);
      received_at.push_back(now);
    });
  }
  Input<T>& in = input<T>("in", InputKind::kTrigger, "anything", 64);
  std::vector<Sample<T>> samples;
  std::vector<TimeNs> received_at;
};

inline const Registry& registry() {
  static const Registry r = [] {
    Registry reg;
    register_board_types(reg);
    register_sensor_types(reg);
    register_error_models(reg);
    reg.add_component<Source<LaserScan>>("test.scan_source", ComponentKind::kUtility, "");
    reg.add_component<Sink<LaserScan>>("test.scan_sink", ComponentKind::kUtility, "");
    reg.add_component<Source<Scalar>>("test.scalar_source", ComponentKind::kUtility, "");
    reg.add_component<Sink<Scalar>>("test.scalar_sink", ComponentKind::kUtility, "");
    reg.add_component<Source<Image>>("test.image_source", ComponentKind::kUtility, "");
    reg.add_component<Sink<Image>>("test.image_sink", ComponentKind::kUtility, "");
    reg.add_component<Source<TofFrame>>("test.tof_source", ComponentKind::kUtility, "");
    reg.add_component<Sink<TofFrame>>("test.tof_sink", ComponentKind::kUtility, "");
    return reg;
  }();
  return r;
}

inline std::unique_ptr<Board> board_from(const std::string& yaml, const std::vector<std::string>& sets = {}) {
  Scenario s = parse_scenario(yaml, "test.yaml");
  for (const auto& set : sets) add_override(s, set);
  return std::make_unique<Board>(s, registry());
}

inline RunSummary run(Board& board, double seconds) {
  SchedulerOptions o;
  o.duration = seconds_to_ns(seconds);
  return Scheduler(board, o).run();
}

}  // namespace vtb::errors::test
