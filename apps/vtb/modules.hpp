#pragma once
// Everything the `vtb` command knows: all modules' component and payload types.

#include "vtb/board/registry.hpp"

namespace vtb::app {

/// A registry with the types of every module linked into the command.
[[nodiscard]] Registry full_registry();

}  // namespace vtb::app
