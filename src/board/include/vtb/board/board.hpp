#pragma once
// The board: all components of a scenario and their connections, checked. Building a board
// creates every component, sets and validates its parameters, configures it, wires and
// type-checks every connection, builds the frame tree from the frames the components declared,
// rejects trigger cycles, and fixes the execution order.

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/board/frames.hpp"
#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/board/types.hpp"

namespace vtb {

/// The board's own component (name "board"): publishes an Event for every runtime parameter
/// change on its output "events", so recordings capture them.
class BoardEvents final : public Component {
 public:
  explicit BoardEvents(const ComponentContext& context) : Component(context) {}
  Output<Event>& events = output<Event>("events", "runtime parameter changes and other board events");
};

class Board {
 public:
  /// Builds the board for `scenario` (throws InputError with file:line:col on any problem). The
  /// board keeps the scenario: move it in where the caller has no further use for it.
  Board(Scenario scenario, const Registry& registry, const Resources* resources = nullptr);
  ~Board();
  Board(const Board&) = delete;
  Board& operator=(const Board&) = delete;

  [[nodiscard]] const Scenario& scenario() const { return scenario_; }
  /// Components in execution order: every producer before its consumers (for passive inputs too,
  /// except where a passive feedback loop makes that impossible), otherwise the scenario's order.
  /// Index 0 is the board's own event component.
  [[nodiscard]] const std::vector<Component*>& order() const { return order_; }
  [[nodiscard]] Component* find(std::string_view name) const;
  [[nodiscard]] Component& get(std::string_view name) const;  // throws InputError
  [[nodiscard]] BoardEvents& events() const { return *events_; }
  /// The registered kind of a component's type (the registry's, kept from building the board);
  /// nullopt for the board's own event component.
  [[nodiscard]] std::optional<ComponentKind> kind_of(const Component& component) const;
  /// The fixed frames every component declared (sensor mounts, world -> map, ...).
  [[nodiscard]] const FrameTree& frames() const { return frames_; }
  /// The moving frames the components declared, in component order (none of a component one of
  /// whose moving frames is declared on an input that is not connected).
  [[nodiscard]] const std::vector<MovingFrame>& moving_frames() const { return moving_frames_; }

  /// Changes a runtime-changeable parameter while running; publishes an Event stamped `now`.
  /// Throws InputError if the parameter does not exist, is not runtime-changeable, or the value is invalid.
  void set_param(std::string_view component, std::string_view param, const nlohmann::json& value, TimeNs now);
  /// The same with a value from the scenario (a scheduled change), read by the parameter's type as
  /// at the start (param_json).
  void set_param(std::string_view component, std::string_view param, const CompactValue& value, TimeNs now);

  /// True once a component asked the run to stop.
  [[nodiscard]] const Component* stop_requester() const;

 private:
  void create_components(const Registry& registry, const Resources* resources);
  void check_schedule();
  /// The runtime-changeable parameter, or an InputError.
  [[nodiscard]] std::pair<Component*, ParamBase*> changeable_param(std::string_view component, std::string_view param) const;
  /// Sets the value and tells the component and the board's event output.
  void change_param(Component& component, ParamBase& param, const nlohmann::json& value, TimeNs now);
  void connect(const ConnectionSpec& connection);
  void build_frames();
  void compute_order();
  template <class IndexOf>
  void order_with_passive_edges(IndexOf index_of);

  Scenario scenario_;
  std::vector<std::unique_ptr<Component>> owned_;
  /// owned_ by name (the names live in the components): lookups stay O(1) on large boards.
  std::unordered_map<std::string_view, Component*> by_name_;
  BoardEvents* events_ = nullptr;
  std::vector<Component*> order_;
  std::map<const Component*, ComponentKind> kinds_;
  FrameTree frames_;
  std::vector<MovingFrame> moving_frames_;
};

/// A scenario's value for `param` as JSON: a string parameter takes a scalar's text as written,
/// every other type the value as yaml_to_json reads it.
[[nodiscard]] nlohmann::json param_json(const ParamBase& param, const CompactValue& value);

/// Sets a parameter from a scenario value (the type decides how the YAML is read); errors are
/// placed at the value's location.
void assign_param(ParamBase& param, const ScenarioValue& value);

}  // namespace vtb
