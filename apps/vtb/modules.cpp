#include "modules.hpp"

namespace vtb::app {

Registry full_registry() {
  Registry registry;
  register_board_types(registry);
  return registry;
}

}  // namespace vtb::app
