#pragma once

/// "Did you mean": the one rule every part uses to suggest a name for a misspelt one (the
/// compiler's diagnostics, `canopy test`'s test files, the simulator's scenarios).

#include <string>
#include <string_view>
#include <vector>

namespace canopy::format {

/// The closest candidate to `name` by edit distance (case-insensitive), or empty when none is
/// close: a typo is at most a third of the name wrong, and at least one edit away.
std::string closestMatch(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace canopy::format
