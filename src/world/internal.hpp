#pragma once
// Helpers shared by the world sources (not installed).

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <string>

#include "vtb/core/error.hpp"

namespace vtb::world::detail {

/// Throws InputError("<field> = <value> must be <rule>") unless `ok`.
inline void require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (!ok) throw InputError(fmt::format("{} = {} must be {}", field, value, rule));
}

inline bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

class Stopwatch {
 public:
  [[nodiscard]] double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace vtb::world::detail
