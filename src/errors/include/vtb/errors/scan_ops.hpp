#pragma once
// Pure operations on laser scans used by the scan error models (and testable on hand-made scans).

#include <cstddef>
#include <utility>
#include <vector>

#include "vtb/sensors/types.hpp"

namespace vtb::errors {

/// Makes beam i look like a beam without return, as an ideal sensor publishes it: range +inf,
/// reflectivity 0, incidence 0, object id 0, hit class none.
void invalidate_beam(LaserScan& scan, std::size_t i);

/// Rows of a scan: maximal runs [begin, end) of consecutive beams with the same elevation (one
/// ring of a 3D scanner; the whole scan for a 2D scanner). Neighbourhood filters stay in a row.
[[nodiscard]] std::vector<std::pair<std::size_t, std::size_t>> scan_rows(const LaserScan& scan);

/// Median of the ranges with a return among the `window` beams centred on each beam of the same
/// row (window odd >= 1; truncated at the ends of a row). Beams without return stay without
/// return; no other field changes.
[[nodiscard]] LaserScan median_filter(const LaserScan& scan, std::size_t window);

/// Mean of the ranges with a return in the same window as median_filter().
[[nodiscard]] LaserScan moving_average(const LaserScan& scan, std::size_t window);

}  // namespace vtb::errors
