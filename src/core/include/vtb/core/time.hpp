#pragma once
// Simulation time: signed 64-bit nanoseconds since the start of the run (or, for recorded data,
// since the recording's epoch). Integer time keeps periodic schedules exact over long runs.

#include <cmath>
#include <cstdint>
#include <limits>

namespace vtb {

using TimeNs = std::int64_t;

inline constexpr TimeNs kNsPerSecond = 1'000'000'000;
inline constexpr TimeNs kTimeMax = std::numeric_limits<TimeNs>::max();

/// Seconds (double) to nanoseconds, rounded to the nearest nanosecond.
[[nodiscard]] inline TimeNs seconds_to_ns(double seconds) {
  return static_cast<TimeNs>(std::llround(seconds * 1e9));
}

[[nodiscard]] inline constexpr double ns_to_seconds(TimeNs t) { return static_cast<double>(t) * 1e-9; }

}  // namespace vtb
