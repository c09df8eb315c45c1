#pragma once
/// The ANTLR-only baseline of the front-end benchmark: lex and parse with the
/// generated CanopyLexer/CanopyParser and nothing else (no AST, no checks).
/// Kept in its own file because it is the only benchmark code that sees
/// ANTLR headers, as compiler/src/syntax/parse/AstBuilder.cpp is in the compiler.

#include <cstddef>
#include <string>

namespace canopy::bench {

/// Lexes and parses `text` as a .task program; returns the number of syntax
/// errors. The parse tree is freed before this returns.
std::size_t antlrLexAndParse(const std::string& text);

}  // namespace canopy::bench
