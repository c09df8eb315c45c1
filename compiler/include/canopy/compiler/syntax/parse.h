#pragma once
/// The parser: .task text to canopy's AST. This is the only entry point to
/// the ANTLR-generated code, which stays inside compiler/src/syntax/parse/.

#include <memory>

#include "canopy/compiler/syntax/ast.h"
#include "canopy/compiler/syntax/diagnostics.h"

namespace canopy {

struct ParseOptions {
  /// Deeper nesting (brackets, prefix operators, decorators, `else if`) is
  /// rejected with E0006 before it can exhaust the stack.
  std::uint32_t max_nesting = 256;
  /// Syntax errors after this many in one file are cascades, not news.
  std::uint32_t max_syntax_errors = 25;
};

/// Parses one file. Always returns a module; on syntax errors it holds what
/// could be recovered and `diags` has the errors.
std::unique_ptr<ast::Module> parseModule(const SourceFile& file, DiagnosticEngine& diags,
                                         const ParseOptions& options = {});

}  // namespace canopy
