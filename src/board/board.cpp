#include "vtb/board/board.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <queue>
#include <unordered_map>

#include "vtb/core/error.hpp"
#include "vtb/core/excerpt.hpp"
#include "vtb/core/suggest.hpp"

namespace vtb {

using nlohmann::json;

json param_json(const ParamBase& param, const CompactValue& value) {
  if (param.type_name() == "string" && value.scalar) return json(value.text);
  return value.json;
}

void assign_param(ParamBase& param, const ScenarioValue& value) {
  try {
    param.set_json(param_json(param, compact_value(value.node)));
  } catch (const InputError& e) {
    throw e.located(value.where);
  }
}

Board::Board(Scenario scenario, const Registry& registry, const Resources* resources) : scenario_(std::move(scenario)) {
  create_components(registry, resources);
  for (const auto& c : scenario_.connections) connect(c);
  build_frames();
  compute_order();
  check_schedule();
}

// Scheduled changes must name runtime parameters with valid values: check now, not mid-run.
void Board::check_schedule() {
  for (const auto& change : scenario_.schedule) {
    Component* component = find(change.component);
    if (component == nullptr) {
      throw InputError(fmt::format("schedule: no component named {}", quote_excerpt(change.component)), change.where(scenario_.path),
                       suggestion_for(change.component, [&] {
                         std::vector<std::string> names;
                         for (const auto* c : order_) names.push_back(c->name());
                         return names;
                       }()));
    }
    ParamBase* param = component->find_param(change.param);
    if (param == nullptr) {
      throw InputError(
          fmt::format("schedule: component '{}' has no parameter {}", change.component, quote_excerpt(change.param)),
          change.where(scenario_.path), suggestion_for(change.param, component->param_names()));
    }
    if (!param->runtime_changeable()) {
      throw InputError(
          fmt::format("schedule: parameter '{}.{}' cannot be changed while running", change.component, change.param),
          change.where(scenario_.path), "`vtb components " + component->type() + "` marks the runtime-changeable ones");
    }
    const json saved = param->value_json();
    try {
      param->set_json(param_json(*param, change.value));
    } catch (const InputError& e) {
      throw e.located(change.where(scenario_.path));
    }
    param->set_json(saved);
  }
}

Board::~Board() = default;

void Board::create_components(const Registry& registry, const Resources* resources) {
  auto events = std::make_unique<BoardEvents>(ComponentContext{"board", "system.board", scenario_.seed, resources});
  events_ = events.get();
  by_name_.emplace(events->name(), events.get());
  owned_.push_back(std::move(events));

  // Overrides by component (there is no board parameter to set; add_override refuses "board").
  std::unordered_map<std::string_view, std::vector<const ParamAssignment*>> overrides;
  for (const auto& o : scenario_.overrides) overrides[o.component].push_back(&o);

  for (const auto& spec : scenario_.components) {
    std::unique_ptr<Component> component;
    try {
      component = registry.create(ComponentContext{spec.name, spec.type, scenario_.seed, resources});
    } catch (const InputError& e) {
      throw e.located(spec.type_where);
    }
    for (const auto& entry : spec.params) {
      ParamBase* param = component->find_param(entry.name);
      if (param == nullptr) {
        throw InputError(fmt::format("component type '{}' has no parameter {}", spec.type, quote_excerpt(entry.name)),
                         entry.key_where,
                         suggestion_for(entry.name, component->param_names()));
      }
      assign_param(*param, entry.value);
    }
    for (const ParamAssignment* po : overrides[spec.name]) {
      const ParamAssignment& o = *po;
      ParamBase* param = component->find_param(o.param);
      if (param == nullptr) {
        throw InputError(fmt::format("component '{}' ({}) has no parameter {}", spec.name, spec.type, quote_excerpt(o.param)),
                         o.where,
                         suggestion_for(o.param, component->param_names()));
      }
      assign_param(*param, o.value);
    }
    for (const auto& param : component->params()) {
      if (!param->has_value()) {
        throw InputError(fmt::format("component '{}' ({}) needs the parameter '{}'", spec.name, spec.type, param->name()),
                         spec.where, param->doc_text().empty() ? std::string{} : param->name() + ": " + param->doc_text());
      }
    }
    try {
      component->configure();
    } catch (const InputError& e) {
      throw InputError(fmt::format("component '{}' ({}): {}", spec.name, spec.type, e.message()),
                       e.where() ? e.where() : std::optional<SourceLocation>(spec.where), e.suggestion());
    }
    if (const auto kind = registry.kind_of(spec.type)) kinds_.emplace(component.get(), *kind);
    by_name_.emplace(component->name(), component.get());
    owned_.push_back(std::move(component));
  }
  for (const auto& o : scenario_.overrides) {
    if (find(o.component) == nullptr || o.component == events_->name()) {
      std::vector<std::string> names;
      for (const auto& c : scenario_.components) names.push_back(c.name);
      throw InputError(fmt::format("no component named {}", quote_excerpt(o.component)), o.where,
                       suggestion_for(o.component, names));
    }
  }
}

Component* Board::find(std::string_view name) const {
  const auto it = by_name_.find(name);
  return it == by_name_.end() ? nullptr : it->second;
}

std::optional<ComponentKind> Board::kind_of(const Component& component) const {
  const auto it = kinds_.find(&component);
  if (it == kinds_.end()) return std::nullopt;
  return it->second;
}

Component& Board::get(std::string_view name) const {
  Component* c = find(name);
  if (c == nullptr) throw InputError(fmt::format("no component named '{}'", name));
  return *c;
}

void Board::connect(const ConnectionSpec& c) {
  const auto names = [&] {  // for a suggestion, only when a name is unknown
    std::vector<std::string> all;
    for (const auto& owned : owned_) all.push_back(owned->name());
    return all;
  };
  Component* producer = find(c.producer);
  if (producer == nullptr) {
    throw InputError(fmt::format("connection '{}': no component named '{}'", c.to_string(), c.producer), c.where,
                     suggestion_for(c.producer, names()));
  }
  Component* consumer = find(c.consumer);
  if (consumer == nullptr) {
    throw InputError(fmt::format("connection '{}': no component named '{}'", c.to_string(), c.consumer), c.where,
                     suggestion_for(c.consumer, names()));
  }
  OutputBase* out = producer->find_output(c.output);
  if (out == nullptr) {
    std::string hint = suggestion_for(c.output, producer->output_names());
    if (producer->find_input(c.output) != nullptr) hint = "'" + c.output + "' is an input; connections go output -> input";
    throw InputError(fmt::format("connection '{}': '{}' ({}) has no output '{}'", c.to_string(), c.producer,
                                 producer->type(), c.output),
                     c.where, hint);
  }
  InputBase* in = consumer->find_input(c.input);
  if (in == nullptr) {
    std::string hint = suggestion_for(c.input, consumer->input_names());
    if (consumer->find_output(c.input) != nullptr) hint = "'" + c.input + "' is an output; connections go output -> input";
    throw InputError(fmt::format("connection '{}': '{}' ({}) has no input '{}'", c.to_string(), c.consumer,
                                 consumer->type(), c.input),
                     c.where, hint);
  }
  if (&out->type() != &in->type()) {
    throw InputError(fmt::format("connection '{}': type mismatch, {}.{} publishes {} but {}.{} takes {}", c.to_string(),
                                 c.producer, c.output, out->type().name, c.consumer, c.input, in->type().name),
                     c.where, "connect ports of the same type (see `vtb components TYPE`)");
  }
  if (in->connected()) {
    throw InputError(fmt::format("connection '{}': input {}.{} is already connected to {}.{}", c.to_string(), c.consumer,
                                 c.input, in->source()->owner().name(), in->source()->name()),
                     c.where, "an input takes one producer");
  }
  out->connect(*in);
}

void Board::build_frames() {
  for (const auto& c : owned_) {
    for (const FrameLink& link : c->declared_frames_) {
      try {
        frames_.add(link);
      } catch (const InputError& e) {
        const ComponentSpec* spec = scenario_.find_component(c->name());
        throw spec != nullptr ? e.located(spec->where) : e;
      }
    }
  }
  for (const auto& c : owned_) {
    // A component's moving frames belong together (map -> odom is meaningful only with the
    // odometry it was computed from): one without a source drops them all.
    const auto& declared = c->declared_moving_frames_;
    if (std::any_of(declared.begin(), declared.end(), [](const auto& d) { return d.output == nullptr && !d.input->connected(); })) {
      continue;
    }
    for (const auto& d : declared) {
      const OutputBase* source = d.output != nullptr ? d.output : d.input->source();
      if (const FrameLink* fixed = frames_.link_to(d.child)) {
        throw InputError(fmt::format("component '{}' declares frame '{}' as moving in '{}', but {} declared it fixed in '{}'",
                                     c->name(), d.child, d.parent, fixed->declared_by, fixed->parent),
                         std::nullopt, "a frame has one parent");
      }
      moving_frames_.push_back(MovingFrame{d.parent, d.child, source, c->name()});
    }
  }
  for (const auto& c : owned_) c->frames_ = &frames_;
}

void Board::compute_order() {
  // 1. Trigger edges must form no cycle (checked here, with the cycle in the message).
  // 2. The execution order puts producers before consumers for trigger *and* passive edges, so a
  //    passive read in an instant sees what its producer published in that instant; a feedback
  //    loop through passive edges is broken at its earliest-declared component.
  // Kahn's algorithm over trigger edges; ties go to scenario order (the board's own component first).
  const std::size_t n = owned_.size();
  std::unordered_map<const Component*, std::size_t> index;
  index.reserve(n);
  for (std::size_t i = 0; i < n; ++i) index.emplace(owned_[i].get(), i);
  auto index_of = [&](const Component* c) {
    const auto it = index.find(c);
    return it == index.end() ? n : it->second;
  };
  std::vector<std::vector<std::size_t>> consumers(n);
  std::vector<std::size_t> pending(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& in : owned_[i]->inputs()) {
      if (!in->connected() || in->kind() != InputKind::kTrigger) continue;
      const std::size_t producer = index_of(&in->source()->owner());
      consumers[producer].push_back(i);
      ++pending[i];
    }
  }
  std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<>> ready;
  for (std::size_t i = 0; i < n; ++i) {
    if (pending[i] == 0) ready.push(i);
  }
  std::size_t sorted = 0;
  while (!ready.empty()) {
    const std::size_t i = ready.top();
    ready.pop();
    ++sorted;
    for (std::size_t j : consumers[i]) {
      if (--pending[j] == 0) ready.push(j);
    }
  }
  if (sorted == n) {
    order_with_passive_edges(index_of);
    return;
  }

  // A cycle: walk trigger edges among the unsorted components until a component repeats.
  std::size_t start = 0;
  while (pending[start] == 0) ++start;
  std::vector<std::size_t> path{start};
  std::vector<bool> on_path(n, false);
  on_path[start] = true;
  for (;;) {
    std::size_t next = n;
    for (std::size_t j : consumers[path.back()]) {
      if (pending[j] > 0) {
        next = j;
        break;
      }
    }
    if (next == n || on_path[next]) {
      if (next != n) path.erase(path.begin(), std::find(path.begin(), path.end(), next));
      path.push_back(next == n ? path.front() : next);
      break;
    }
    on_path[next] = true;
    path.push_back(next);
  }
  std::string cycle;
  for (std::size_t k = 0; k < path.size(); ++k) cycle += (k ? " -> " : "") + owned_[path[k]]->name();
  // Point at the connection that closes the cycle.
  SourceLocation where{scenario_.path};
  const std::string& from = owned_[path[path.size() - 2]]->name();
  const std::string& to = owned_[path.back()]->name();
  for (const auto& c : scenario_.connections) {
    if (c.producer == from && c.consumer == to) where = c.where;
  }
  throw InputError("trigger cycle: " + cycle, where,
                   "make one input of the cycle passive, or break the loop; trigger inputs must form no cycle");
}

template <class IndexOf>
void Board::order_with_passive_edges(IndexOf index_of) {
  const std::size_t n = owned_.size();
  std::vector<std::vector<std::pair<std::size_t, bool>>> consumers(n);  // (consumer, is_trigger)
  std::vector<std::size_t> pending_trigger(n, 0);
  std::vector<std::size_t> pending_all(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& in : owned_[i]->inputs()) {
      if (!in->connected()) continue;
      const std::size_t producer = index_of(&in->source()->owner());
      if (producer == i) continue;  // a component reading its own output passively
      const bool trigger = in->kind() == InputKind::kTrigger;
      consumers[producer].emplace_back(i, trigger);
      ++pending_all[i];
      if (trigger) ++pending_trigger[i];
    }
  }
  std::vector<bool> placed(n, false);
  std::priority_queue<std::size_t, std::vector<std::size_t>, std::greater<>> ready;
  for (std::size_t i = 0; i < n; ++i) {
    if (pending_all[i] == 0) ready.push(i);
  }
  while (order_.size() < n) {
    if (ready.empty()) {
      // Only passive feedback remains: release the earliest component with no trigger producer left.
      for (std::size_t i = 0; i < n; ++i) {
        if (!placed[i] && pending_trigger[i] == 0) {
          ready.push(i);
          break;
        }
      }
    }
    const std::size_t i = ready.top();
    ready.pop();
    if (placed[i]) continue;
    placed[i] = true;
    order_.push_back(owned_[i].get());
    for (const auto& [j, trigger] : consumers[i]) {
      if (trigger) --pending_trigger[j];
      if (--pending_all[j] == 0 && !placed[j]) ready.push(j);
    }
  }
}

std::pair<Component*, ParamBase*> Board::changeable_param(std::string_view component_name,
                                                         std::string_view param_name) const {
  Component& component = get(component_name);
  ParamBase* param = component.find_param(param_name);
  if (param == nullptr) {
    throw InputError(fmt::format("component '{}' has no parameter '{}'", component_name, param_name), std::nullopt,
                     suggestion_for(param_name, component.param_names()));
  }
  if (!param->runtime_changeable()) {
    throw InputError(fmt::format("parameter '{}.{}' cannot be changed while running", component_name, param_name));
  }
  return {&component, param};
}

void Board::set_param(std::string_view component_name, std::string_view param_name, const CompactValue& value,
                      TimeNs now) {
  const auto [component, param] = changeable_param(component_name, param_name);
  change_param(*component, *param, param_json(*param, value), now);
}

void Board::set_param(std::string_view component_name, std::string_view param_name, const json& value, TimeNs now) {
  const auto [component, param] = changeable_param(component_name, param_name);
  change_param(*component, *param, value, now);
}

void Board::change_param(Component& component, ParamBase& param, const json& value, TimeNs now) {
  const json before = param.value_json();
  param.set_json(value);
  component.on_param_changed(param);
  events_->events.publish(now, Event{"param_change",
                                     fmt::format("{}.{}: {} -> {}", component.name(), param.name(), before.dump(),
                                                 param.value_json().dump()),
                                     json{{"component", component.name()},
                                          {"param", param.name()},
                                          {"old", before},
                                          {"new", param.value_json()}}});
}

const Component* Board::stop_requester() const {
  for (const auto& c : owned_) {
    if (c->stop_requested()) return c.get();
  }
  return nullptr;
}

}  // namespace vtb
