#include "vtb/core/suggest.hpp"

#include <algorithm>
#include <numeric>

namespace vtb {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + cost});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string closest_name(std::string_view name, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, name.size() / 3) + 1;
  for (const auto& candidate : candidates) {
    const std::size_t d = edit_distance(name, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  // A candidate that contains the name (or vice versa) is a good guess too: "laser" -> "sim.laser_2d".
  if (best.empty() && name.size() >= 3) {
    for (const auto& candidate : candidates) {
      if (candidate.find(name) != std::string::npos || name.find(candidate) != std::string_view::npos) {
        return candidate;
      }
    }
  }
  return best;
}

std::string suggestion_for(std::string_view name, const std::vector<std::string>& candidates) {
  const std::string best = closest_name(name, candidates);
  if (!best.empty()) return "did you mean '" + best + "'?";
  if (candidates.empty()) return {};
  std::string text = "known: ";
  const std::size_t shown = std::min<std::size_t>(candidates.size(), 12);
  for (std::size_t i = 0; i < shown; ++i) {
    if (i > 0) text += ", ";
    text += candidates[i];
  }
  if (shown < candidates.size()) text += ", ...";
  return text;
}

}  // namespace vtb
