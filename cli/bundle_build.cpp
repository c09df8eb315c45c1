// Shared by `canopy sim` and `canopy test` (bundle_build.h).

#include "bundle_build.h"

#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <iostream>

#include "canopy/compiler/compilation.h"
#include "canopy/compiler/lower/bundle_writer.h"

namespace canopy::cli {

namespace fs = std::filesystem;

/// The simulator's node plugin: beside this `canopy` in the build tree, or installed next to it.
/// A file the build puts in `build_dir` (a folder of the build tree beside cli/) and an install
/// beside the program or in lib/canopy/, or empty.
std::string findBeside(const fs::path& exe, const std::string& build_dir, const char* name) {
  const fs::path dir = exe.parent_path();
  for (const fs::path& candidate :
       {dir / ".." / build_dir / name, dir / name, dir / ".." / "lib" / "canopy" / name}) {
    std::error_code error;
    if (fs::is_regular_file(candidate, error)) return fs::weakly_canonical(candidate).string();
  }
  return {};
}

/// `name` in one of $PATH's folders, or empty.
std::string findInPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string_view rest = path ? path : "/usr/bin:/bin";
  while (!rest.empty()) {
    const auto colon = rest.find(':');
    const fs::path candidate = fs::path(rest.substr(0, colon)) / name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    rest = colon == std::string_view::npos ? std::string_view{} : rest.substr(colon + 1);
  }
  return {};
}

/// A new folder for a report: /tmp/canopy-<what>-<program>-<date>-XXXXXX.
std::string newReportDir(const std::string& what, const std::string& program) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/canopy-" + what + "-" +
                        fs::path(program).stem().string() + "-" + stamp + "-XXXXXX";
  if (::mkdtemp(pattern.data()) == nullptr) return {};
  return pattern;
}

/// Compiles `file` into the bundle folder `dir`; prints diagnostics. Returns 0, 1 or 2.
int compileBundle(const std::string& file, const FrontEndOptions& options, const std::string& dir) {
  CompileOptions co;
  co.node_manifests = options.node_manifests;
  Compilation c(co);
  if (!c.parseFile(file) || !c.ioError().empty()) {
    std::cerr << "canopy: error: " << c.ioError() << '\n';
    return 2;
  }
  const split::SplitProgram* program = c.split();
  DiagnosticEngine::RenderOptions render;
  render.color = options.color == "always" || (options.color == "auto" && ::isatty(2));
  if (options.diagnostics == "json") {
    c.diags().printJson(std::cout);
  } else {
    c.diags().printText(std::cerr, render);
  }
  if (c.diags().hasErrors() || program == nullptr) return 1;
  lower::Bundle bundle = lower::buildBundle(c, *program);
  if (!bundle.problems.empty()) {
    std::cerr << lower::describeProblems(bundle, c.sources());
    return 1;
  }
  if (std::string error = lower::writeBundle(bundle, dir); !error.empty()) {
    std::cerr << "canopy: error: " << error << '\n';
    return 2;
  }
  return 0;
}

}  // namespace canopy::cli
