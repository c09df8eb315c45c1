#pragma once
/// Generates large, valid .task programs for the front-end benchmark: a
/// fleet of many robots, robot-side actions and trees, planner trees that
/// call them, with the mix of declarations, composites, decorators, named
/// arguments, expressions and comments that hand-written programs have.

#include <cstddef>
#include <string>

namespace canopy::bench {

/// A program of about `targetLines` lines (never fewer) that `canopy check`
/// accepts without a diagnostic. The same count always gives the same text.
std::string generateProgram(std::size_t target_lines);

}  // namespace canopy::bench
