#pragma once
// Parsing and formatting text in tests, and the AST outline without source
// positions that "same meaning" is compared by.

#include <memory>
#include <regex>
#include <sstream>
#include <string>

#include "canopy/compiler/syntax/ast_printer.h"
#include "canopy/compiler/syntax/formatter.h"
#include "canopy/compiler/syntax/parse.h"

namespace canopy::testing {

struct Parsed {
  SourceManager sources;
  DiagnosticEngine diags{sources};
  std::unique_ptr<ast::Module> module;

  Parsed(const std::string& path, std::string text) {
    FileId id = sources.add(path, std::move(text));
    module = parseModule(sources.file(id), diags);
  }
  bool ok() const { return !diags.hasErrors(); }
  std::string errors() const {
    std::ostringstream out;
    diags.printText(out, {});
    return out.str();
  }
  /// `--emit=ast` without the `<l:c-l:c>` ranges.
  std::string outline() const {
    std::ostringstream out;
    printAst(out, *module, sources);
    static const std::regex kRange(R"( <\d+:\d+-\d+:\d+>)");
    return std::regex_replace(out.str(), kRange, "");
  }
};

}  // namespace canopy::testing
