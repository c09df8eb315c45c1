#pragma once
/// One run of the compiler front end: the stages in order, each named, so
/// `--emit=STAGE` can stop after any of them.
///
///   parse  read the root file and every module it imports, build ASTs
///   check  resolve names, check types and placement (sema.h), then the
///          split's own checks (split/split_pipeline.h: instantiate,
///          assign-hosts, check-split)
///   split  one tree per host, joined by action channels

#include <memory>
#include <string>
#include <vector>

#include "canopy/compiler/sema/sema.h"
#include "canopy/compiler/split/split_ir.h"
#include "canopy/compiler/syntax/ast.h"
#include "canopy/compiler/syntax/diagnostics.h"
#include "canopy/compiler/syntax/parse.h"

namespace canopy {

struct CompileOptions {
  ParseOptions parse;
  /// User-node manifests (JSON written by the runtime's node registry), whose
  /// nodes are declared as if a module declared them.
  std::vector<std::string> node_manifests;
};

class Compilation {
 public:
  explicit Compilation(CompileOptions options = {});

  /// Stage `parse` from a file on disk. Returns false when the root file
  /// cannot be read (a usage error, reported in `ioError()`); syntax errors
  /// go to diags().
  bool parseFile(const std::string& path);
  /// Stage `parse` from text (tests, the fuzzer, stdin).
  void parseText(const std::string& path, std::string text);
  /// Stage `check`. Runs only if parsing found no errors; the split's checks
  /// run only for a program with a fleet and no errors so far.
  bool check();
  /// Stage `split`, after `check`. Null when there were errors or the
  /// program has no fleet.
  const split::SplitProgram* split();

  SourceManager& sources() { return sources_; }
  DiagnosticEngine& diags() { return diags_; }
  const std::string& ioError() const { return io_error_; }
  const ast::Module& root() const { return *modules_.at(root_index_); }
  ast::Module& root() { return *modules_.at(root_index_); }
  const Program* program() const { return program_.get(); }
  /// All modules, imports first and the root module last.
  std::vector<ast::Module*> modules() const;

 private:
  void loadPrelude();
  void loadManifests();
  std::size_t load(const std::string& path, std::string text);
  void resolveImports(std::size_t module_index);

  CompileOptions options_;
  SourceManager sources_;
  DiagnosticEngine diags_;
  std::vector<std::unique_ptr<ast::Module>> modules_;
  std::vector<std::string> loaded_keys_;  ///< per module: canonical path or std name
  std::size_t root_index_ = 0;
  std::string io_error_;
  std::unique_ptr<Program> program_;
  std::unique_ptr<split::SplitProgram> split_;
  bool checked_ = false;
};

}  // namespace canopy
