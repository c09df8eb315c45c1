#pragma once
/// `canopy compile --emit=ast`: the AST as an indented outline with the
/// source range of every node, for golden tests and for debugging the parser.

#include <iosfwd>

#include "canopy/compiler/syntax/ast.h"

namespace canopy {

void printAst(std::ostream& out, const ast::Module& module, const SourceManager& sources);

}  // namespace canopy
