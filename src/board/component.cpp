#include "vtb/board/component.hpp"

#include <fmt/format.h>

#include "vtb/core/error.hpp"

namespace vtb {

Component::Component(const ComponentContext& context)
    : name_(context.name),
      type_(context.type),
      resources_(context.resources),
      rng_(derive_seed(context.scenario_seed, context.name)) {
  enabled_ = &param<bool>("enabled", true).doc(
      "switch the component on or off; a disabled component publishes nothing (a disabled filter passes its input "
      "through unchanged)");
}

Component::~Component() = default;

double Component::rate_hz() const { return rate_hz_ != nullptr ? rate_hz_->value() : 0.0; }

TimeNs Component::phase_ns() const { return phase_s_ != nullptr ? seconds_to_ns(phase_s_->value()) : 0; }

void Component::periodic(double default_rate_hz, double max_rate_hz) {
  rate_hz_ = &param<double>("rate_hz", default_rate_hz)
                  .unit("Hz")
                  .range(1e-6, max_rate_hz)
                  .doc("how often the component runs (sim time)");
  phase_s_ = &param<double>("phase_s", 0.0).unit("s").range(0.0, 1e6).doc("time of the first run after the start");
}

void Component::run_bypass() {
  for (auto& forward : bypasses_) forward();
}

void Component::declare_frame(std::string child, std::string_view parent, const Isometry3& T_parent_child) {
  declared_frames_.push_back(FrameLink{std::string(parent), std::move(child), T_parent_child, name_});
}

void Component::declare_moving_frame(std::string_view child, std::string_view parent, const OutputBase& source) {
  declared_moving_frames_.push_back(MovingDeclaration{std::string(parent), std::string(child), &source, nullptr});
}

void Component::declare_moving_frame(std::string_view child, std::string_view parent, const InputBase& source) {
  declared_moving_frames_.push_back(MovingDeclaration{std::string(parent), std::string(child), nullptr, &source});
}

const FrameTree& Component::frames() const {
  static const FrameTree kEmpty;
  return frames_ != nullptr ? *frames_ : kEmpty;
}

void Component::request_stop(std::string reason) {
  stop_reason_ = reason.empty() ? std::string("stop requested") : std::move(reason);
}

namespace {
template <class Vec>
auto* find_named(const Vec& items, std::string_view name) {
  for (const auto& item : items) {
    if (item->name() == name) return item.get();
  }
  return static_cast<decltype(items.front().get())>(nullptr);
}
template <class Vec>
std::vector<std::string> names_of(const Vec& items) {
  std::vector<std::string> names;
  for (const auto& item : items) names.push_back(item->name());
  return names;
}
}  // namespace

OutputBase* Component::find_output(std::string_view port) const { return find_named(outputs_, port); }
InputBase* Component::find_input(std::string_view port) const { return find_named(inputs_, port); }
ParamBase* Component::find_param(std::string_view param_name) const { return find_named(params_, param_name); }
std::vector<std::string> Component::output_names() const { return names_of(outputs_); }
std::vector<std::string> Component::input_names() const { return names_of(inputs_); }
std::vector<std::string> Component::param_names() const { return names_of(params_); }

void Component::add_output(std::unique_ptr<OutputBase> port) {
  if (find_output(port->name()) != nullptr || find_input(port->name()) != nullptr) {
    throw std::logic_error(fmt::format("{}: port '{}' declared twice", type_, port->name()));
  }
  outputs_.push_back(std::move(port));
}

void Component::add_input(std::unique_ptr<InputBase> port) {
  if (find_output(port->name()) != nullptr || find_input(port->name()) != nullptr) {
    throw std::logic_error(fmt::format("{}: port '{}' declared twice", type_, port->name()));
  }
  inputs_.push_back(std::move(port));
}

void Component::register_param(std::unique_ptr<ParamBase> p) {
  if (find_param(p->name()) != nullptr) {
    throw std::logic_error(fmt::format("{}: parameter '{}' declared twice", type_, p->name()));
  }
  params_.push_back(std::move(p));
}

}  // namespace vtb
