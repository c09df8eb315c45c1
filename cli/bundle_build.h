#pragma once
/// What `canopy sim` and `canopy test` share: compiling a program into a bundle folder, finding
/// the programs and plugins installed or built beside `canopy`, and a fresh report folder.

#include <filesystem>
#include <string>

#include "commands.h"

namespace canopy::cli {

/// The simulator's node plugin, found with findBeside(exe, "sim/nav", kNavPlugin).
inline constexpr const char* kNavPlugin = "libcanopy_nav_sim.so";

/// A file the build puts in `build_dir` (a folder of the build tree beside cli/), or an install
/// beside the program or in lib/canopy/; empty when there is none.
std::string findBeside(const std::filesystem::path& exe, const std::string& build_dir,
                       const char* name);
/// `name` in one of $PATH's folders, or empty.
std::string findInPath(const std::string& name);
/// A new folder for a report: $TMPDIR/canopy-<what>-<program>-<date>-XXXXXX; empty on failure.
std::string newReportDir(const std::string& what, const std::string& program);
/// Compiles `file` into the bundle folder `dir`; prints diagnostics. Returns 0, 1 or 2.
int compileBundle(const std::string& file, const FrontEndOptions& options, const std::string& dir);

}  // namespace canopy::cli
