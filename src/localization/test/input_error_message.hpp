#pragma once
// Test helper: the message of the InputError that `f` throws ("(no InputError)" if none).

#include <string>

#include "vtb/core/error.hpp"

namespace vtb::localization::test {

template <typename F>
std::string input_error_message(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.message();
  }
  return "(no InputError)";
}

}  // namespace vtb::localization::test
