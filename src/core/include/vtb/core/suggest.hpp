#pragma once
// "Did you mean ...?" for error messages: the closest known name by edit distance.

#include <string>
#include <string_view>
#include <vector>

namespace vtb {

/// Levenshtein distance between two strings.
[[nodiscard]] std::size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate closest to `name`, or "" when none is reasonably close.
[[nodiscard]] std::string closest_name(std::string_view name, const std::vector<std::string>& candidates);

/// "did you mean 'x'?" when a close candidate exists, else "known: a, b, c" (shortened).
[[nodiscard]] std::string suggestion_for(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace vtb
