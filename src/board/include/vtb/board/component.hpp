#pragma once
// Component: the unit of the IO-board. A component declares its ports and parameters in its
// constructor; the board sets parameter values, calls configure(), wires the connections, then
// the scheduler calls start(), tick()/react() and stop().
//
//   class Gain final : public Component {
//    public:
//     explicit Gain(const ComponentContext& ctx) : Component(ctx) {}
//     void react(TimeNs) override { in_.consume([&](const Sample<Scalar>& s) { ... out_.publish(...); }); }
//    private:
//     Input<Scalar>& in_ = input<Scalar>("in", InputKind::kTrigger, "value to scale");
//     Output<Scalar>& out_ = output<Scalar>("out", "scaled value");
//     Param<double>& gain_ = param<double>("gain", 1.0).doc("factor").runtime();
//   };

#include <concepts>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "vtb/board/frames.hpp"
#include "vtb/board/param.hpp"
#include "vtb/board/port.hpp"
#include "vtb/board/resources.hpp"
#include "vtb/core/random.hpp"
#include "vtb/core/time.hpp"

namespace vtb {

class Board;

/// What a component is told when it is created.
struct ComponentContext {
  std::string name;                 ///< unique instance name in the scenario ("laser_front")
  std::string type;                 ///< registered type ("sim.laser_2d")
  std::uint64_t scenario_seed = 0;  ///< the scenario seed; the component's stream derives from it
  const Resources* resources = nullptr;  ///< world and other shared read-only data (may be null)
};

/// Counters kept by the scheduler for each component (summary.json, `vtb run` report).
struct ComponentStats {
  std::uint64_t ticks = 0;     ///< periodic runs
  std::uint64_t reactions = 0; ///< triggered runs
  std::int64_t time_ns = 0;    ///< wall time spent inside tick/react
};

class Component {
 public:
  explicit Component(const ComponentContext& context);
  virtual ~Component();
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;

  // ---- lifecycle (overridden by components) ----
  /// Parameters are set and valid. Check combinations here (throw InputError) and allocate.
  /// Ports may still be declared here (e.g. a playback source declares one per recorded topic).
  virtual void configure() {}
  /// Connections are in place; the run is about to begin at `start_time`.
  virtual void start(TimeNs /*start_time*/) {}
  /// A periodic component's scheduled instant.
  virtual void tick(TimeNs /*now*/) {}
  /// A trigger input received fresh data in this instant, or a wakeup the component requested is
  /// due. (A periodic component that is due and triggered in the same instant gets only tick(),
  /// which should then read its inputs too.)
  virtual void react(TimeNs /*now*/) {}
  /// The run is over (also after a failure of another component).
  virtual void stop() {}
  /// A runtime-changeable parameter was changed while running.
  virtual void on_param_changed(const ParamBase& /*param*/) {}
  /// Component-specific statistics for the run summary (metrics, detector scores, ...).
  [[nodiscard]] virtual nlohmann::json report() const { return nlohmann::json::object(); }

  // ---- introspection ----
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::string& type() const { return type_; }
  [[nodiscard]] bool enabled() const { return enabled_->value(); }
  [[nodiscard]] bool periodic() const { return rate_hz_ != nullptr; }
  [[nodiscard]] double rate_hz() const;
  [[nodiscard]] TimeNs phase_ns() const;
  [[nodiscard]] const std::vector<std::unique_ptr<OutputBase>>& outputs() const { return outputs_; }
  [[nodiscard]] const std::vector<std::unique_ptr<InputBase>>& inputs() const { return inputs_; }
  [[nodiscard]] const std::vector<std::unique_ptr<ParamBase>>& params() const { return params_; }
  [[nodiscard]] OutputBase* find_output(std::string_view port) const;
  [[nodiscard]] InputBase* find_input(std::string_view port) const;
  [[nodiscard]] ParamBase* find_param(std::string_view param) const;
  [[nodiscard]] std::vector<std::string> output_names() const;
  [[nodiscard]] std::vector<std::string> input_names() const;
  [[nodiscard]] std::vector<std::string> param_names() const;
  /// The seed of this component's random stream (derived from the scenario seed and the name).
  [[nodiscard]] std::uint64_t stream_seed() const { return rng_.seed(); }

  [[nodiscard]] ComponentStats& stats() { return stats_; }
  [[nodiscard]] const ComponentStats& stats() const { return stats_; }

  // ---- scheduling state (used by the board and scheduler) ----
  [[nodiscard]] bool triggered() const { return triggered_; }
  void clear_triggered() { triggered_ = false; }
  void mark_triggered() { triggered_ = true; }
  [[nodiscard]] bool stop_requested() const { return !stop_reason_.empty(); }
  [[nodiscard]] const std::string& stop_reason() const { return stop_reason_; }
  /// When disabled, the component's bypass pairs (if any) forward fresh input samples unchanged.
  [[nodiscard]] bool has_bypass() const { return !bypasses_.empty(); }
  void run_bypass();

 protected:
  /// Declares an output port. `frame` is the default frame of samples published on it.
  template <Payload T>
  Output<T>& output(std::string port, std::string doc, std::string frame = {}) {
    auto owned = std::make_unique<Output<T>>(*this, std::move(port), std::move(doc),
                                             Frame(frame.empty() ? name_ : frame));
    Output<T>& ref = *owned;
    add_output(std::move(owned));
    return ref;
  }
  /// Declares an input port that keeps up to `depth` unread samples before counting drops.
  template <Payload T>
  Input<T>& input(std::string port, InputKind kind, std::string doc, std::size_t depth = 16) {
    auto owned = std::make_unique<Input<T>>(*this, std::move(port), kind, std::move(doc), depth);
    Input<T>& ref = *owned;
    add_input(std::move(owned));
    return ref;
  }
  /// Declares a required parameter (the scenario must set it).
  template <ParamValue T>
  Param<T>& param(std::string param_name) {
    return add_param(std::make_unique<Param<T>>(std::move(param_name)));
  }
  /// Declares a parameter with a default.
  template <ParamValue T>
  Param<T>& param(std::string param_name, T default_value) {
    return add_param(std::make_unique<Param<T>>(std::move(param_name), std::move(default_value)));
  }
  Param<std::int64_t>& param(std::string param_name, int default_value) {
    return param<std::int64_t>(std::move(param_name), std::int64_t{default_value});
  }
  Param<std::string>& param(std::string param_name, const char* default_value) {
    return param<std::string>(std::move(param_name), std::string(default_value));
  }
  /// A parameter bound to an option field (of an algorithm's Options struct the component holds,
  /// declared before the parameters): its default is the field's value now, and every value it
  /// takes is written into the field. The Options struct is the one place of defaults and its
  /// validate() the one place that checks; the declaration adds name, unit, range and doc:
  ///   bind("gate_sigma", options_.likelihood.gate_sigma).range(0.1, 100.0).doc("...");
  /// The field must outlive the component's parameters (a member of the component).
  template <class Field>
    requires ParamValue<Field>
  Param<Field>& bind(std::string param_name, Field& field) {
    return param<Field>(std::move(param_name), Field(field)).write_to([&field](const Field& v) { field = v; });
  }
  /// An integer field (counts, sizes) as an int parameter.
  template <std::integral Field>
    requires(!std::same_as<Field, bool> && !std::same_as<Field, std::int64_t>)
  Param<std::int64_t>& bind(std::string param_name, Field& field) {
    return param<std::int64_t>(std::move(param_name), static_cast<std::int64_t>(field))
        .write_to([&field](const std::int64_t& v) { field = static_cast<Field>(v); });
  }
  /// An enumeration field as a string parameter, one of `names` (in that order).
  template <class Field>
    requires std::is_enum_v<Field>
  Param<std::string>& bind(std::string param_name, Field& field, std::vector<std::pair<std::string, Field>> names) {
    std::string current;
    std::vector<std::string> choices;
    for (const auto& [n, v] : names) {
      choices.push_back(n);
      if (v == field) current = n;
    }
    return param<std::string>(std::move(param_name), current)
        .one_of(std::move(choices))
        .write_to([&field, names = std::move(names)](const std::string& v) {
          for (const auto& [n, e] : names)
            if (n == v) field = e;
        });
  }
  /// Makes the component periodic: adds the parameters `rate_hz` and `phase_s`.
  void periodic(double default_rate_hz, double max_rate_hz = 1e6);
  /// When the component is disabled, samples on `in` are forwarded unchanged to `out`
  /// (error models: a switched-off model passes data through bit-identically).
  template <Payload T>
  void bypass(Input<T>& in, Output<T>& out) {
    bypasses_.push_back([&in, &out] {
      in.consume([&out](const Sample<T>& s) { out.forward(s); });
    });
  }

  /// Declares a fixed frame this component defines: `child` sits at T_parent_child in `parent`
  /// (a sensor's mount: declare_frame(name(), kBaseLinkFrame, T_base_sensor)). Call it in
  /// configure(); the board builds its frame tree from every component's declarations.
  void declare_frame(std::string child, std::string_view parent, const Isometry3& T_parent_child);
  /// Declares that the samples of `source` (an output of this component) place `child` in
  /// `parent` over time: their pose is T_parent_child at their stamp (the localization's map ->
  /// odom). Only a recording's transform tree uses it.
  void declare_moving_frame(std::string_view child, std::string_view parent, const OutputBase& source);
  /// The same for the samples arriving on `source` (an input of this component): the output
  /// connected to it carries the transform (the dead reckoning a localization uses: odom ->
  /// base_link). A component's moving frames belong together: while such an input is not
  /// connected, none of them is declared.
  void declare_moving_frame(std::string_view child, std::string_view parent, const InputBase& source);
  /// The board's frame tree, from start() on (an empty tree for a component outside a board).
  [[nodiscard]] const FrameTree& frames() const;

  /// Adopts an output port made at run time (Registry::make_output); returns it.
  OutputBase& adopt_output(std::unique_ptr<OutputBase> port) {
    OutputBase& ref = *port;
    add_output(std::move(port));
    return ref;
  }

  /// This component's own random stream.
  [[nodiscard]] RandomStream& rng() { return rng_; }
  /// Shared read-only resources of the run (may be null in unit tests).
  [[nodiscard]] const Resources* resources() const { return resources_; }
  /// Asks the scheduler to end the run after the current instant.
  void request_stop(std::string reason);
  /// Asks for react() at sim time `at` (must lie after the current instant; a playback source
  /// publishes recorded samples at their exact times this way).
  void request_wakeup(TimeNs at) { wakeups_.push_back(at); }

 public:
  /// Wakeups requested since the last call (the scheduler drains them after each run).
  [[nodiscard]] std::vector<TimeNs> take_wakeups() { return std::exchange(wakeups_, {}); }

 private:
  friend class Board;
  void add_output(std::unique_ptr<OutputBase> port);
  void add_input(std::unique_ptr<InputBase> port);
  template <ParamValue T>
  Param<T>& add_param(std::unique_ptr<Param<T>> p) {
    Param<T>& ref = *p;
    register_param(std::move(p));
    return ref;
  }
  void register_param(std::unique_ptr<ParamBase> p);

  std::string name_;
  std::string type_;
  const Resources* resources_;
  RandomStream rng_;
  std::vector<std::unique_ptr<OutputBase>> outputs_;
  std::vector<std::unique_ptr<InputBase>> inputs_;
  std::vector<std::unique_ptr<ParamBase>> params_;
  std::vector<std::function<void()>> bypasses_;
  Param<bool>* enabled_ = nullptr;
  Param<double>* rate_hz_ = nullptr;
  Param<double>* phase_s_ = nullptr;
  ComponentStats stats_;
  bool triggered_ = false;
  std::string stop_reason_;
  std::vector<TimeNs> wakeups_;
  struct MovingDeclaration {
    std::string parent;
    std::string child;
    const OutputBase* output = nullptr;  // one of output, input
    const InputBase* input = nullptr;
  };
  std::vector<FrameLink> declared_frames_;
  std::vector<MovingDeclaration> declared_moving_frames_;
  const FrameTree* frames_ = nullptr;  // set by the board
};

}  // namespace vtb
