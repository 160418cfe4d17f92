#include "modules.hpp"

#include "vtb/errors/register.hpp"
#include "vtb/experiment/register.hpp"
#include "vtb/perception/register.hpp"
#include "vtb/localization/visual_gps_component.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/robot/register.hpp"
#include "vtb/sensors/types.hpp"

namespace vtb::app {

Registry full_registry() {
  Registry registry;
  register_board_types(registry);
  register_robot_types(registry);
  register_sensor_types(registry);
  register_error_models(registry);
  register_perception_types(registry);
  localization::register_localization_types(registry);
  record::register_record_types(registry);
  register_experiment_types(registry);
  return registry;
}

}  // namespace vtb::app
