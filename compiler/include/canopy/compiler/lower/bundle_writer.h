#pragma once
/// BundleWriter: a split program -> the files of a bundle (format/bundle.h,
/// docs/bundle-format.md).
///
/// Before: Compilation::split() succeeded.
/// After:  `files` maps each relative path (`manifest.json`, `hosts/<host>.tree`,
///         `types/<Type>.tree`) to its bytes, deterministic for the same sources; or
///         `problems` lists what this version cannot lower, and there are no files.

#include <map>
#include <string>
#include <vector>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/lower/expression_lowering.h"

namespace canopy::lower {

struct Bundle {
  std::map<std::string, std::string> files;
  std::vector<LoweringError> problems;
};

Bundle buildBundle(Compilation& compilation, const split::SplitProgram& program);

/// Writes the files under `dir` (created if needed). Returns an error message, or empty.
std::string writeBundle(const Bundle& bundle, const std::string& dir);

/// `file:line:col: error: message` lines for the problems.
std::string describeProblems(const Bundle& bundle, const SourceManager& sources);

}  // namespace canopy::lower
