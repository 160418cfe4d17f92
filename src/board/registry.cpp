#include "vtb/board/registry.hpp"

#include <fmt/format.h>

#include "vtb/core/error.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb {

using nlohmann::json;

std::string_view to_string(ComponentKind kind) {
  switch (kind) {
    case ComponentKind::kSimulatedSensor: return "simulated_sensor";
    case ComponentKind::kRealSensor: return "real_sensor";
    case ComponentKind::kVirtualSensor: return "virtual_sensor";
    case ComponentKind::kErrorModel: return "error_model";
    case ComponentKind::kPerception: return "perception";
    case ComponentKind::kLocalization: return "localization";
    case ComponentKind::kExperiment: return "experiment";
    case ComponentKind::kSimulation: return "simulation";
    case ComponentKind::kUtility: return "utility";
  }
  return "utility";
}

std::optional<ComponentKind> parse_component_kind(std::string_view name) {
  for (const ComponentKind kind :
       {ComponentKind::kSimulatedSensor, ComponentKind::kRealSensor, ComponentKind::kVirtualSensor,
        ComponentKind::kErrorModel, ComponentKind::kPerception, ComponentKind::kLocalization, ComponentKind::kExperiment,
        ComponentKind::kSimulation, ComponentKind::kUtility}) {
    if (to_string(kind) == name) return kind;
  }
  return std::nullopt;
}

void Registry::add_component_type(ComponentTypeInfo info) {
  const std::string key = info.type;
  if (!components_.emplace(key, std::move(info)).second) {
    throw std::logic_error("component type registered twice: " + key);
  }
}

void Registry::add_payload_type(const PayloadType& type) {
  auto [it, inserted] = payloads_.emplace(type.name, &type);
  if (!inserted && it->second != &type) throw std::logic_error("two payload types named " + type.name);
}

void Registry::add_section(std::string section, SectionHandler handler) {
  if (!sections_.emplace(section, std::move(handler)).second) {
    throw std::logic_error("scenario section handled twice: " + section);
  }
}

std::unique_ptr<OutputBase> Registry::make_output(const PayloadType& type, Component& owner, std::string port,
                                                  std::string doc, Frame frame) const {
  auto it = output_factories_.find(type.name);
  if (it == output_factories_.end()) {
    throw InputError(fmt::format("payload type '{}' is not registered", type.name), std::nullopt,
                     suggestion_for(type.name, payload_names()));
  }
  return it->second(owner, std::move(port), std::move(doc), frame);
}

const SectionHandler* Registry::find_section(std::string_view section) const {
  auto it = sections_.find(section);
  return it == sections_.end() ? nullptr : &it->second;
}

void apply_sections(const Registry& registry, Scenario& scenario, Resources& resources) {
  // Section handlers may look at component types (the robot section wires inputs by their role).
  if (resources.find<Registry>() == nullptr) resources.put(std::shared_ptr<const Registry>(&registry, [](const Registry*) {}));
  const std::pair<const char*, ScenarioValue*> sections[] = {
      {"world", &scenario.world}, {"map", &scenario.map}, {"robot", &scenario.robot}, {"record", &scenario.record}};
  for (const auto& [name, value] : sections) {
    if (!value->node.IsDefined() || value->node.IsNull()) continue;
    const SectionHandler* handler = registry.find_section(name);
    if (handler == nullptr) {
      throw InputError(fmt::format("this build of vtb has no module for the '{}' section", name), value->where);
    }
    const ScenarioValue copy = *value;  // the handler may change the scenario it is part of
    (*handler)(copy, scenario, resources);
  }
}

const ComponentTypeInfo* Registry::find_component(std::string_view type) const {
  auto it = components_.find(type);
  return it == components_.end() ? nullptr : &it->second;
}

std::optional<ComponentKind> Registry::kind_of(std::string_view type) const {
  const ComponentTypeInfo* info = find_component(type);
  if (info == nullptr) return std::nullopt;
  return info->kind;
}

const PayloadType* Registry::find_payload(std::string_view name) const {
  auto it = payloads_.find(name);
  return it == payloads_.end() ? nullptr : it->second;
}

std::vector<std::string> Registry::component_types() const {
  std::vector<std::string> types;
  for (const auto& [name, info] : components_) types.push_back(name);
  return types;
}

std::vector<std::string> Registry::payload_names() const {
  std::vector<std::string> names;
  for (const auto& [name, type] : payloads_) names.push_back(name);
  return names;
}

std::unique_ptr<Component> Registry::create(const ComponentContext& context) const {
  const ComponentTypeInfo* info = find_component(context.type);
  if (info == nullptr) {
    throw InputError(fmt::format("unknown component type '{}'", context.type), std::nullopt,
                     suggestion_for(context.type, component_types()) + "; `vtb components` lists all types");
  }
  return info->create(context);
}

json Registry::describe(std::string_view type) const {
  const ComponentTypeInfo* info = find_component(type);
  if (info == nullptr) {
    throw InputError(fmt::format("unknown component type '{}'", type), std::nullopt,
                     suggestion_for(type, component_types()));
  }
  const auto prototype = info->create(ComponentContext{"prototype", info->type, 0, nullptr});
  json inputs = json::array();
  for (const auto& in : prototype->inputs()) {
    inputs.push_back({{"name", in->name()},
                      {"type", in->type().name},
                      {"kind", in->kind() == InputKind::kTrigger ? "trigger" : "passive"},
                      {"doc", in->doc()}});
  }
  json outputs = json::array();
  for (const auto& out : prototype->outputs()) {
    outputs.push_back({{"name", out->name()}, {"type", out->type().name}, {"doc", out->doc()}});
  }
  json params = json::array();
  for (const auto& p : prototype->params()) {
    params.push_back({{"name", p->name()},
                      {"type", p->type_name()},
                      {"default", p->default_json()},
                      {"required", p->required()},
                      {"unit", p->unit_text()},
                      {"range", p->range_text()},
                      {"runtime", p->runtime_changeable()},
                      {"doc", p->doc_text()}});
  }
  return json{{"type", info->type},
              {"kind", to_string(info->kind)},
              {"doc", info->doc},
              {"periodic", prototype->periodic()},
              {"inputs", inputs},
              {"outputs", outputs},
              {"params", params}};
}

}  // namespace vtb
