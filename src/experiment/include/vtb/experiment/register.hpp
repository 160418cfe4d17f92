#pragma once
// The experiment module's registrations: experiment.localization_metrics.

namespace vtb {
class Registry;
void register_experiment_types(Registry& registry);
}  // namespace vtb
