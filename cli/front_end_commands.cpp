// `canopy check` and `canopy compile`: run the front end's stages and print
// diagnostics or the requested stage's output.

#include <unistd.h>

#include <fstream>
#include <iostream>

#include "canopy/compiler/ast_printer.h"
#include "canopy/compiler/compilation.h"
#include "commands.h"

namespace canopy::cli {

void addFrontEndOptions(CLI::App& app, FrontEndOptions& options) {
  app.add_option("--diagnostics", options.diagnostics, "How to print diagnostics")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--color", options.color, "Colour diagnostics")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  app.add_option("--nodes", options.nodeManifests,
                 "A node manifest (JSON) of user C++ nodes to check calls against")
      ->check(CLI::ExistingFile);
}

namespace {

void printDiagnostics(Compilation& c, const FrontEndOptions& options) {
  if (options.diagnostics == "json") {
    c.diags().printJson(std::cout);
    return;
  }
  DiagnosticEngine::RenderOptions render;
  render.color = options.color == "always" || (options.color == "auto" && ::isatty(2));
  c.diags().printText(std::cerr, render);
}

/// Runs parse (and check unless `stopAfterParse`), printing diagnostics.
/// Returns the exit status so far: 0, 1 or 2.
int runFrontEnd(Compilation& c, const std::string& file, const FrontEndOptions& options,
                bool stopAfterParse) {
  bool read = file == "-" ? (c.parseText("<stdin>", std::string(std::istreambuf_iterator<char>(std::cin), {})), true)
                          : c.parseFile(file);
  if (!read || !c.ioError().empty()) {
    std::cerr << "canopy: error: " << c.ioError() << '\n';
    return 2;
  }
  if (!stopAfterParse) c.check();
  printDiagnostics(c, options);
  return c.diags().hasErrors() ? 1 : 0;
}

}  // namespace

Command addCheck(CLI::App& app) {
  auto* cmd = app.add_subcommand("check", "Check a .task program and report every error in it");
  cmd->footer(
      "Exit status: 0 no errors, 1 the program has errors, 2 usage or I/O error.\n"
      "Example:\n  canopy check examples/patrol/patrol.task");
  auto file = std::make_shared<std::string>();
  auto options = std::make_shared<FrontEndOptions>();
  cmd->add_option("file", *file, "The .task program ('-' reads standard input)")->required();
  addFrontEndOptions(*cmd, *options);
  return [file, options] {
    CompileOptions co;
    co.nodeManifests = options->nodeManifests;
    Compilation c(co);
    return runFrontEnd(c, *file, *options, false);
  };
}

Command addCompile(CLI::App& app) {
  auto* cmd = app.add_subcommand("compile", "Compile a .task program");
  cmd->footer(
      "Stages for --emit:\n"
      "  ast     the syntax tree with source positions (after parsing)\n"
      "  check   nothing but diagnostics (after semantic checks)\n"
      "Example:\n  canopy compile --emit=ast examples/patrol/patrol.task");
  auto file = std::make_shared<std::string>();
  auto emit = std::make_shared<std::string>("check");
  auto out = std::make_shared<std::string>();
  auto options = std::make_shared<FrontEndOptions>();
  cmd->add_option("file", *file, "The .task program ('-' reads standard input)")->required();
  cmd->add_option("--emit", *emit, "What to print")
      ->check(CLI::IsMember({"ast", "check"}))
      ->capture_default_str();
  cmd->add_option("-o,--output", *out, "Write the output here instead of standard output");
  addFrontEndOptions(*cmd, *options);
  return [file, emit, out, options] {
    CompileOptions co;
    co.nodeManifests = options->nodeManifests;
    Compilation c(co);
    int status = runFrontEnd(c, *file, *options, *emit == "ast");
    if (status != 0) return status;
    std::ofstream fileOut;
    if (!out->empty()) {
      fileOut.open(*out);
      if (!fileOut) {
        std::cerr << "canopy: error: cannot write `" << *out << "`\n";
        return 2;
      }
    }
    std::ostream& o = out->empty() ? std::cout : fileOut;
    if (*emit == "ast") printAst(o, c.root(), c.sources());
    return 0;
  };
}

}  // namespace canopy::cli
