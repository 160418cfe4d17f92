#pragma once
// Registration of the error models (component types "error.*") and the `--ideal` helper.

#include <cstddef>

namespace vtb {
class Registry;
struct Scenario;
}  // namespace vtb

namespace vtb::errors {

/// Adds every error.* component type to the registry.
void register_error_models(Registry& registry);

/// Switches all error models of a scenario off at once (`vtb run --ideal`): adds the override
/// `<name>.enabled=false` for every component whose type the registry knows as an error model
/// (ComponentKind::kErrorModel). Disabled error models pass their input through bit-identically.
/// Returns the number of models switched off.
std::size_t disable_error_models(Scenario& scenario, const Registry& registry);

}  // namespace vtb::errors

namespace vtb {
using errors::disable_error_models;
using errors::register_error_models;
}  // namespace vtb
