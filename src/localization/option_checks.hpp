#pragma once
// Checks shared by the particle filter's option structs (private to the module). Each throws
// InputError "particle filter option <field> = <value> (must be <rule>)", the field named by its
// path in ParticleFilterOptions (e.g. "kidnap.patience"), so that a user can find it.

#include <cmath>
#include <cstddef>
#include <string_view>

#include <fmt/format.h>

#include "vtb/core/error.hpp"

namespace vtb::localization::detail {

[[nodiscard]] inline InputError bad_option(std::string_view field, double value, std::string_view rule) {
  return InputError(fmt::format("particle filter option {} = {} (must be {})", field, value, rule));
}

inline void require_nonnegative(std::string_view field, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) throw bad_option(field, value, ">= 0 and finite");
}

inline void require_positive(std::string_view field, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) throw bad_option(field, value, "> 0 and finite");
}

/// A rate or fraction in (0, 1].
inline void require_rate(std::string_view field, double value) {
  if (!(value > 0.0 && value <= 1.0)) throw bad_option(field, value, "in (0, 1]");
}

inline void require_count(std::string_view field, std::size_t value) {
  if (value == 0) throw InputError(fmt::format("particle filter option {} = 0 (must be > 0)", field));
}

}  // namespace vtb::localization::detail
