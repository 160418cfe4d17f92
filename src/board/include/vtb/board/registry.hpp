#pragma once
// The registry of component types (by dotted name: "sim.laser_2d", "error.gaussian_noise") and
// payload types (by stable name: "vtb.LaserScan"). Each module has a register function that adds
// its types; the `vtb` command builds one registry with all of them.

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vtb/board/component.hpp"
#include "vtb/board/scenario.hpp"

namespace vtb {

/// Handles a top-level scenario section owned by a module (`world`, `robot`, `record`): called
/// before the board is built, it may add shared resources (the world) and components/connections
/// to the scenario (the rover). It throws InputError, located in the section, on bad input.
using SectionHandler = std::function<void(const ScenarioValue& section, Scenario& scenario, Resources& resources)>;

/// What a component type is in the method's picture of a testbed. Code that must treat a family
/// of components alike (`--ideal` switches every error model off, playback replaces the simulated
/// sensors, a view groups the palette) asks the registry for the kind, never the type's name.
enum class ComponentKind {
  kSimulatedSensor,  ///< an ideal sensor on the simulated world (sim.laser_2d, sim.gps, ...)
  kRealSensor,       ///< a real device's API
  kVirtualSensor,    ///< recorded data or algorithm results presented as sensor data (playback)
  kErrorModel,       ///< ideal -> realistic samples (error.*); a disabled one passes data through
  kPerception,       ///< detectors and other perception on sensor data
  kLocalization,     ///< the localization unit and its filters
  kExperiment,       ///< scoring against ground truth, metrics
  kSimulation,       ///< the simulated robot itself (rover motion, truth)
  kUtility,          ///< plumbing: constants, gains, counters, stop conditions
};
/// "simulated_sensor", "error_model", ...
[[nodiscard]] std::string_view to_string(ComponentKind kind);
/// The kind named by to_string(); nullopt for anything else.
[[nodiscard]] std::optional<ComponentKind> parse_component_kind(std::string_view name);

struct ComponentTypeInfo {
  std::string type;
  ComponentKind kind = ComponentKind::kUtility;
  std::string doc;  ///< one paragraph: what the component does
  std::function<std::unique_ptr<Component>(const ComponentContext&)> create;
};

class Registry {
 public:
  template <class C>
    requires std::derived_from<C, Component> && std::constructible_from<C, const ComponentContext&>
  void add_component(std::string type, ComponentKind kind, std::string doc) {
    add_component_type(ComponentTypeInfo{std::move(type), kind, std::move(doc), [](const ComponentContext& ctx) {
                                           return std::unique_ptr<Component>(std::make_unique<C>(ctx));
                                         }});
  }
  void add_component_type(ComponentTypeInfo info);

  template <Payload T>
  void add_payload() {
    add_payload_type(payload_type<T>());
    output_factories_[std::string(PayloadTraits<T>::name)] = [](Component& owner, std::string port, std::string doc,
                                                                   Frame frame) -> std::unique_ptr<OutputBase> {
      return std::make_unique<Output<T>>(owner, std::move(port), std::move(doc), frame);
    };
  }
  void add_payload_type(const PayloadType& type);

  /// An output port for a payload type known only by name at run time (playback). Throws
  /// InputError for a type this registry does not know.
  [[nodiscard]] std::unique_ptr<OutputBase> make_output(const PayloadType& type, Component& owner, std::string port,
                                                        std::string doc, Frame frame) const;

  /// Registers the handler of a top-level scenario section ("world", "robot", "record").
  void add_section(std::string section, SectionHandler handler);
  [[nodiscard]] const SectionHandler* find_section(std::string_view section) const;

  [[nodiscard]] const ComponentTypeInfo* find_component(std::string_view type) const;
  /// The kind of a registered type; nullopt for an unknown one.
  [[nodiscard]] std::optional<ComponentKind> kind_of(std::string_view type) const;
  [[nodiscard]] const PayloadType* find_payload(std::string_view name) const;
  [[nodiscard]] std::vector<std::string> component_types() const;
  [[nodiscard]] std::vector<std::string> payload_names() const;

  /// Creates a component; throws InputError with a suggestion for an unknown type.
  [[nodiscard]] std::unique_ptr<Component> create(const ComponentContext& context) const;

  /// A description of one component type (ports, parameters, docs) as JSON.
  [[nodiscard]] nlohmann::json describe(std::string_view type) const;

 private:
  std::map<std::string, ComponentTypeInfo, std::less<>> components_;
  std::map<std::string, const PayloadType*, std::less<>> payloads_;
  std::map<std::string, SectionHandler, std::less<>> sections_;
  using OutputFactory = std::unique_ptr<OutputBase> (*)(Component&, std::string, std::string, Frame);
  std::map<std::string, OutputFactory, std::less<>> output_factories_;
};

/// Adds the board's built-in payload types and the util.* components.
void register_board_types(Registry& registry);

/// Runs the section handlers for the scenario's `world`, `map`, `robot` and `record` sections (in
/// that order); a present section without a registered handler is an error.
void apply_sections(const Registry& registry, Scenario& scenario, Resources& resources);

}  // namespace vtb
