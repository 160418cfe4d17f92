#include "vtb/errors/scan_ops.hpp"

#include <algorithm>
#include <cassert>

namespace vtb::errors {

void invalidate_beam(LaserScan& scan, std::size_t i) {
  scan.range_m[i] = LaserScan::kNoReturn;
  scan.reflectivity[i] = 0.0F;
  scan.incidence_rad[i] = 0.0F;
  scan.object_id[i] = 0;
  scan.hit_class[i] = HitClass::kNone;
}

std::vector<std::pair<std::size_t, std::size_t>> scan_rows(const LaserScan& scan) {
  std::vector<std::pair<std::size_t, std::size_t>> rows;
  const std::size_t n = scan.size();
  std::size_t begin = 0;
  for (std::size_t i = 1; i <= n; ++i) {
    if (i == n || scan.elevation_rad[i] != scan.elevation_rad[begin]) {
      rows.emplace_back(begin, i);
      begin = i;
    }
  }
  return rows;
}

namespace {

template <class Reduce>
LaserScan window_filter(const LaserScan& scan, std::size_t window, Reduce reduce) {
  assert(window % 2 == 1);
  assert(scan.consistent());
  LaserScan out = scan;
  const std::size_t half = window / 2;
  std::vector<float> values;
  values.reserve(window);
  for (const auto& [begin, end] : scan_rows(scan)) {
    for (std::size_t i = begin; i < end; ++i) {
      if (!scan.has_return(i)) continue;
      values.clear();
      const std::size_t lo = i - std::min(half, i - begin);
      const std::size_t hi = std::min(end, i + half + 1);
      for (std::size_t j = lo; j < hi; ++j) {
        if (scan.has_return(j)) values.push_back(scan.range_m[j]);
      }
      out.range_m[i] = reduce(values);
    }
  }
  return out;
}

}  // namespace

LaserScan median_filter(const LaserScan& scan, std::size_t window) {
  return window_filter(scan, window, [](std::vector<float>& v) {
    const std::size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
    const float upper = v[mid];
    if (v.size() % 2 == 1) return upper;
    // Even count (window truncated or beams without return): the mean of the two middle values.
    const float lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
    return static_cast<float>(0.5 * (static_cast<double>(lower) + static_cast<double>(upper)));
  });
}

LaserScan moving_average(const LaserScan& scan, std::size_t window) {
  return window_filter(scan, window, [](const std::vector<float>& v) {
    double sum = 0.0;
    for (float x : v) sum += static_cast<double>(x);
    return static_cast<float>(sum / static_cast<double>(v.size()));
  });
}

}  // namespace vtb::errors
