#pragma once
/// `canopy fmt`: prints a parsed module back as .task text in the one
/// canonical layout (2-space indent, one statement per line, minimal
/// parentheses, long arrays one element per line). It prints from the AST,
/// so layout never depends on how the input was spaced; only comments and
/// blank lines are taken from the source positions.
///
/// Before: the module parsed without syntax errors (an ErrorExpr has no
/// spelling). After: parsing the result gives the same AST apart from source
/// positions, the same multiset of comments, and formatting it again changes
/// nothing.

#include <string>
#include <vector>

#include "canopy/compiler/syntax/ast.h"

namespace canopy {

/// Where a comment goes: `///` and `//` lines above the node that follows
/// them; a comment after a node on the node's line stays after it on the
/// same line; comments before a block's `}` stay inside the block. A comment
/// inside a single-line construct (`Foo(a, /* x */ b)`) moves to the line
/// above it, since that construct is printed on one line.
std::string formatModule(const ast::Module& module);

/// The texts of the module's comments, sorted. Formatting must not change
/// it: `canopy fmt` refuses to write a file when it would.
std::vector<std::string> commentTexts(const ast::Module& module);

}  // namespace canopy
