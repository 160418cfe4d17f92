#include "modules.hpp"

#include "vtb/errors/register.hpp"
#include "vtb/localization/visual_gps_component.hpp"
#include "vtb/perception/landmarks.hpp"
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
  registry.add_payload<LandmarkObservations>();
  localization::register_localization_types(registry);
  record::register_record_types(registry);
  return registry;
}

}  // namespace vtb::app
