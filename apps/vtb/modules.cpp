#include "modules.hpp"

#include "vtb/sensors/types.hpp"

namespace vtb::app {

Registry full_registry() {
  Registry registry;
  register_board_types(registry);
  register_sensor_types(registry);
  return registry;
}

}  // namespace vtb::app
