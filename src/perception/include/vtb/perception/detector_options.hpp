#pragma once
// The one check of a detector's options (laser and stereo detectors): the Options struct's
// validate() throws InputError naming the field; the error then also names the component.

#include <fmt/format.h>

#include <optional>

#include "vtb/board/component.hpp"
#include "vtb/core/error.hpp"

namespace vtb::perception {

template <class Options>
void check_detector_options(const Component& component, const Options& options) {
  try {
    options.validate();
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} ({}): {}", component.name(), component.type(), e.message()), std::nullopt,
                     "fix the parameter");
  }
}

}  // namespace vtb::perception
